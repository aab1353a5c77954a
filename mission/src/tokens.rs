//! The one tokenizer of mission text (issue 14): the parser, the
//! vocabulary and the constitutional check all read a mission through
//! [`words`], so that they agree on what its words are.
//!
//! - Lower-case runs of letters or digits; everything else separates
//!   (`"Shelf-B!"` → `shelf`, `b`).
//! - A `.` or `,` between digits stays in the number (`"1.5"`).
//! - An arrow (`->`, `=>`, `→`) is the word `to` ("blue cup -> packing").
//! - A numbered list's numbers ("1. go to rack a 2. pick up box 1", "1)
//!   …" at the start of the text or a line, then 2, 3 …) are not words;
//!   each item is a sentence.
//! - Contractions are read as the words they stand for: `where's` →
//!   `where is`, `you're` → `you are`, `don't` → `do not`, `I'm` → `i am`,
//!   `we'll` → `we will`, `I've` → `i have`, `let's` → `let us`; a
//!   possessive `'s`
//!   (`worker-2's`) is dropped.
//! - At most [`MAX_SCAN_CHARS`] characters are read.

use crate::lexicon::{Class, Words};
/// Only the first this many characters of a text are read.
pub const MAX_SCAN_CHARS: usize = 65_536;

/// Words before which `'s` is "is" (else it is a possessive).
const IS_BEFORE: &Words = &Words(Class::IsBefore);

/// What a contraction's tail after the apostrophe stands for, with the
/// word it leaves before it.
fn contraction(head: &str, tail: &str) -> Option<(String, &'static str)> {
    let w = |s: &str| s.to_string();
    match tail {
        "s" if head == "let" => Some((w(head), "us")),
        "s" if IS_BEFORE.contains(&head) => Some((w(head), "is")),
        "s" => Some((w(head), "")),
        "re" => Some((w(head), "are")),
        "m" => Some((w(head), "am")),
        "ll" => Some((w(head), "will")),
        "ve" => Some((w(head), "have")),
        "d" => Some((w(head), "would")),
        "t" => match head {
            "won" => Some(("will".into(), "not")),
            "can" => Some(("can".into(), "not")),
            h => h.strip_suffix('n').map(|h| (h.to_string(), "not")),
        },
        _ => None,
    }
}

fn is_apostrophe(c: char) -> bool {
    c == '\'' || c == '\u{2019}'
}

/// The lower-case words of `text` (see the module's rules).
pub fn words(text: &str) -> Vec<String> {
    words_and_sentences(text).0
}

/// Whether `c` ends a sentence ("." not within a number, "!", "?", ";",
/// ":", a line break).
fn ends_sentence(c: char) -> bool {
    matches!(c, '.' | '!' | '?' | ';' | ':' | '\n' | '\u{2026}')
}

/// [`words`], and the index of the first word of every sentence after
/// the first (a sentence ends at [`ends_sentence`]; empty ones are not
/// counted).
pub fn words_and_sentences(text: &str) -> (Vec<String>, Vec<usize>) {
    let mut breaks: Vec<usize> = Vec::new();
    let out = scan(text, &mut breaks);
    breaks.dedup();
    breaks.retain(|&b| b > 0 && b < out.len());
    (out, breaks)
}

fn scan(text: &str, breaks: &mut Vec<usize>) -> Vec<String> {
    let chars: Vec<char> = text.chars().take(MAX_SCAN_CHARS).collect();
    let mut out: Vec<String> = Vec::with_capacity(chars.len() / 4);
    let mut cur = String::with_capacity(8);
    // A numbered list: the number the next item has, and where the line
    // (or the text, or what follows a ':') started among the words.
    let mut list_next: u64 = 1;
    let mut line_start = 0;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_ascii_alphanumeric() {
            cur.push(c.to_ascii_lowercase());
            i += 1;
            continue;
        }
        if !c.is_ascii() && c.is_alphanumeric() {
            cur.extend(c.to_lowercase());
            i += 1;
            continue;
        }
        let next_digit = chars.get(i + 1).is_some_and(|n| n.is_ascii_digit());
        let in_number = (c == '.' || c == ',')
            && !cur.is_empty()
            && cur.chars().all(|d| d.is_ascii_digit())
            && next_digit;
        if in_number {
            cur.push('.');
            i += 1;
            continue;
        }
        // "blue cup -> packing": an arrow is "to".
        let arrow = match c {
            '\u{2192}' => 1,
            '-' | '=' if chars.get(i + 1) == Some(&'>') => 2,
            _ => 0,
        };
        if arrow > 0 {
            if !cur.is_empty() {
                out.push(std::mem::replace(&mut cur, String::with_capacity(8)));
            }
            out.push("to".into());
            i += arrow;
            continue;
        }
        if is_apostrophe(c) && !cur.is_empty() {
            let tail_len = chars[i + 1..]
                .iter()
                .take_while(|t| t.is_alphabetic())
                .count();
            let tail: String = chars[i + 1..i + 1 + tail_len]
                .iter()
                .flat_map(|t| t.to_lowercase())
                .collect();
            if let Some((head, extra)) = contraction(&cur, &tail) {
                out.push(head);
                if !extra.is_empty() {
                    out.push(extra.to_string());
                }
                cur.clear();
                i += 1 + tail_len;
                continue;
            }
        }
        // "1. go to rack a 2. pick up box 1": the items' numbers are not
        // words; each item is a sentence.
        let marker = matches!(c, '.' | ')')
            && cur.parse::<u64>().ok() == Some(list_next)
            && (list_next > 1 || out.len() == line_start)
            && chars[i + 1..]
                .iter()
                .find(|n| !n.is_whitespace())
                .is_some_and(|n| n.is_alphabetic());
        if marker {
            cur.clear();
            breaks.push(out.len());
            list_next += 1;
            i += 1;
            continue;
        }
        if !cur.is_empty() {
            out.push(std::mem::replace(&mut cur, String::with_capacity(8)));
        }
        if ends_sentence(c) {
            breaks.push(out.len());
        }
        if matches!(c, '\n' | ':') {
            line_start = out.len();
        }
        i += 1;
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(s: &str) -> Vec<String> {
        words(s)
    }

    fn w_of(s: &str) -> String {
        words(s).join(" ")
    }

    #[test]
    fn words_split_on_punctuation_and_keep_decimals() {
        assert_eq!(w("Shelf-B!"), ["shelf", "b"]);
        assert_eq!(w("drive at 1.5 m/s"), ["drive", "at", "1.5", "m", "s"]);
        assert_eq!(w("lift 2,5 kg"), ["lift", "2.5", "kg"]);
        assert_eq!(
            w("go to shelf a. then stop"),
            ["go", "to", "shelf", "a", "then", "stop"]
        );
        assert_eq!(w("1.2.3"), ["1.2", "3"]);
        assert_eq!(w("cup->kitchen"), ["cup", "to", "kitchen"]);
        assert_eq!(w("cup \u{2192} kitchen"), ["cup", "to", "kitchen"]);
    }

    #[test]
    fn contractions_are_the_words_they_stand_for() {
        assert_eq!(w("where's the bottle?"), ["where", "is", "the", "bottle"]);
        assert_eq!(w("you\u{2019}re done"), ["you", "are", "done"]);
        assert_eq!(w("don't hit it"), ["do", "not", "hit", "it"]);
        assert_eq!(w("won't"), ["will", "not"]);
        assert_eq!(w("I'm here"), ["i", "am", "here"]);
        assert_eq!(w("worker-2's cup"), ["worker", "2", "cup"]);
        assert_eq!(
            w("the cup that's on the table"),
            ["the", "cup", "that", "is", "on", "the", "table"]
        );
        assert_eq!(w("'quoted'"), ["quoted"]);
        assert_eq!(w("let's go"), ["let", "us", "go"]);
    }

    #[test]
    fn sentences_start_after_stops() {
        let (words, breaks) = words_and_sentences("Human-1 is near. Go to shelf a; then stop! ok");
        assert_eq!(words[breaks[0]], "go");
        assert_eq!(words[breaks[1]], "then");
        assert_eq!(words[breaks[2]], "ok");
        assert_eq!(
            words_and_sentences("drive at 1.5 m/s").1,
            Vec::<usize>::new()
        );
        assert_eq!(words_and_sentences("...go.").1, Vec::<usize>::new());
        let (w, b) = words_and_sentences("1. go to rack a 2. pick up box 1 3. go home");
        assert_eq!(w.join(" "), "go to rack a pick up box 1 go home");
        assert_eq!(b, [4, 8]);
        let (w, _) = words_and_sentences("Steps:\n1. dock\n2) go to box 2. then stop");
        assert_eq!(w.join(" "), "steps dock go to box 2 then stop");
        // Not a list: a number ending a sentence, or a decimal.
        assert_eq!(w_of("take box 1. go home"), "take box 1 go home");
        assert_eq!(w_of("drive at 1.5 m/s"), "drive at 1.5 m s");
    }

    #[test]
    fn only_the_first_characters_are_read() {
        let long = "a ".repeat(MAX_SCAN_CHARS);
        assert_eq!(words(&long).len(), MAX_SCAN_CHARS / 2);
    }
}
