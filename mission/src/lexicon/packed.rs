//! A read-only map from words to a small value, for the look-ups made on
//! every word of every mission: a word of at most 15 bytes is its own key
//! (its bytes and length packed into a `u128`), found by one multiply and
//! a short probe with no string comparison; longer words go to a plain
//! map. Also the FNV hasher of the maps that hash words.

use std::collections::HashMap;

/// FNV-1a: the look-ups hash short words on every token; SipHash's
/// protection against chosen keys is not needed for the compiled-in words.
#[derive(Default)]
pub struct Fnv(u64);

/// A `HashMap`/`HashSet` hasher for the short, compiled-in or scenario
/// words the readers look up on every token.
pub type FastHash = std::hash::BuildHasherDefault<Fnv>;

impl std::hash::Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut h = if self.0 == 0 {
            0xcbf2_9ce4_8422_2325
        } else {
            self.0
        };
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        self.0 = h;
    }
}

/// Words to `V`, built once, then only read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackedMap<V: Copy> {
    /// Open addressing, a power of two long; key 0 marks an empty slot
    /// (no word packs to 0: its length is in the key).
    keys: Vec<u128>,
    vals: Vec<Option<V>>,
    shift: u32,
    long: HashMap<Box<str>, V, FastHash>,
}

/// The key of a word of 1 to 15 bytes: its bytes, and its length in the
/// top byte (so that no two words share a key, NUL bytes or not).
#[inline]
fn pack(word: &str) -> Option<u128> {
    let b = word.as_bytes();
    if b.is_empty() || b.len() > 15 {
        return None;
    }
    let n = b.len();
    let lo = load(&b[..n.min(8)]);
    let hi = load(&b[n.min(8)..]) | (n as u64) << 56;
    Some(u128::from(hi) << 64 | u128::from(lo))
}

/// Up to 8 bytes as a little-endian `u64`, in two overlapping loads (the
/// bytes both loads read are the same, so OR-ing them is exact).
#[inline]
fn load(b: &[u8]) -> u64 {
    let n = b.len();
    let le4 = |s: &[u8]| s.iter().rev().fold(0u64, |a, c| a << 8 | u64::from(*c));
    match n {
        8 => b.try_into().map_or(0, u64::from_le_bytes),
        4..=7 => {
            let lo = b[..4].try_into().map_or(0, u32::from_le_bytes);
            let hi = b[n - 4..].try_into().map_or(0, u32::from_le_bytes);
            u64::from(lo) | u64::from(hi) << (8 * (n - 4))
        }
        _ => le4(b),
    }
}

impl<V: Copy> PackedMap<V> {
    /// The map of `entries` (a word given twice keeps its last value).
    pub fn new<'w>(entries: impl IntoIterator<Item = (&'w str, V)>) -> PackedMap<V> {
        let entries: Vec<(&str, V)> = entries.into_iter().collect();
        let slots = (entries.len() * 2).next_power_of_two().max(16);
        let mut m = PackedMap {
            keys: vec![0; slots],
            vals: vec![None; slots],
            shift: 64 - slots.trailing_zeros(),
            long: HashMap::default(),
        };
        for (w, v) in entries {
            match pack(w) {
                Some(k) => {
                    let i = m.slot(k);
                    m.keys[i] = k;
                    m.vals[i] = Some(v);
                }
                None => {
                    m.long.insert(w.into(), v);
                }
            }
        }
        m
    }

    /// The slot of `k`: where it is, or the empty one where it would be.
    #[inline]
    fn slot(&self, k: u128) -> usize {
        let mask = self.keys.len() - 1;
        let h = ((k as u64) ^ ((k >> 64) as u64)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut i = (h >> self.shift) as usize;
        while self.keys[i] != 0 && self.keys[i] != k {
            i = (i + 1) & mask;
        }
        i
    }

    /// The value of `word`, if it has one.
    #[inline]
    pub fn get(&self, word: &str) -> Option<V> {
        match pack(word) {
            Some(k) if !self.keys.is_empty() => self.vals[self.slot(k)],
            Some(_) => None,
            None => self.long.get(word).copied(),
        }
    }

    /// Whether `word` is in the map.
    pub fn contains(&self, word: &str) -> bool {
        self.get(word).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_and_long_words_are_found_and_others_not() {
        let long = "a-word-longer-than-fifteen-bytes";
        let m = PackedMap::new([("go", 1u8), ("to", 2), ("kitchen", 3), (long, 4), ("go", 5)]);
        assert_eq!(m.get("go"), Some(5));
        assert_eq!(m.get("to"), Some(2));
        assert_eq!(m.get("kitchen"), Some(3));
        assert_eq!(m.get(long), Some(4));
        assert_eq!(m.get("kitche"), None);
        assert_eq!(m.get("kitchens"), None);
        assert_eq!(m.get(""), None);
        assert_eq!(m.get("go\0"), None);
        let nul = PackedMap::new([("g\0", 1u8)]);
        assert_eq!(nul.get("g"), None);
        assert_eq!(nul.get("g\0"), Some(1));
        let empty: PackedMap<u8> = PackedMap::default();
        assert_eq!(empty.get("go"), None);
    }

    #[test]
    fn many_words_all_found() {
        let words: Vec<String> = (0..5000).map(|i| format!("w{i}")).collect();
        let m = PackedMap::new(words.iter().enumerate().map(|(i, w)| (w.as_str(), i)));
        for (i, w) in words.iter().enumerate() {
            assert_eq!(m.get(w), Some(i));
        }
        assert_eq!(m.get("w5000"), None);
    }
}
