//! The words a mission may use: the fixed grammar words (verbs and their
//! synonyms, prepositions, quantifiers, pronouns, filler words) and the
//! words taken from a loaded scenario (location names and aliases, object
//! ids, kinds and colours, door ids), with the facts the parser needs about
//! each thing (where it is, which place it is nearest to).
//!
//! [`Vocabulary::from_scenario`] builds it once per scenario; [`words`]
//! splits a mission's text into the lower-case words the parser reads;
//! [`Vocabulary::is_known`] and [`Vocabulary::suggest`] back the
//! `unknown_word` error. The grammar that gives the words their meaning is
//! in [`crate::parser`]; `docs/missions.md` lists every word.

use crate::lexicon::Class;
use crate::templates;
use flotilla_protocol::scenario::Scenario;
use std::collections::BTreeSet;

mod words;
pub use words::*;

/// A named place of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// Canonical name (`shelf-b`): what tasks carry as their target.
    pub name: String,
    /// Kind (`shelf`, `room`, `station`…): "the shelf", "all the shelves".
    pub kind: String,
    /// Where a robot stands to be at the place.
    pub position: [f32; 2],
    /// Other names ("shelf b", "rack b").
    pub aliases: Vec<String>,
}

/// An object of the scenario, with the place it is nearest to.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// The id tasks carry (`cup-red`).
    pub id: String,
    /// Kind, lower case (`cup`): "the cup", "all the cups".
    pub kind: String,
    /// Colour, lower case: "the red cup".
    pub colour: String,
    /// Where it rests at the start of the scenario.
    pub position: [f32; 2],
    /// Whether a gripper can take it.
    pub graspable: bool,
    /// Name of the location nearest to the object ("the cup on the table").
    pub nearest: String,
    /// Name of the nearest location of kind `room`, when the scenario has
    /// one ("the cup in the kitchen").
    pub room: Option<String>,
    /// The words of the id beyond the kind (`box-blue` → `["blue"]`), which
    /// may qualify the kind ("the blue box", "box 1", "the heavy crate").
    pub qualifiers: Vec<String>,
}

/// A door of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// The id open/close tasks carry (`door-exit`).
    pub id: String,
    /// Centre of the door.
    pub center: [f32; 2],
    /// Open at the start of the scenario.
    pub open: bool,
    /// Name of the location nearest to the door.
    pub nearest: String,
    /// The words of the id beyond "door" (`door-kitchen` → `["kitchen"]`).
    pub qualifiers: Vec<String>,
}

/// Everything a mission can name in one scenario, and every word the
/// parser accepts.
#[derive(Debug, Clone, PartialEq)]
pub struct Vocabulary {
    locations: Vec<Location>,
    objects: Vec<Object>,
    doors: Vec<Door>,
    dock: String,
    /// `(words, location index)`, longest first.
    location_phrases: Vec<(Vec<String>, usize)>,
    /// `(words of the id, object index)`, longest first.
    object_phrases: Vec<(Vec<String>, usize)>,
    /// `(words of the id, door index)`, longest first.
    door_phrases: Vec<(Vec<String>, usize)>,
    known: BTreeSet<String>,
    /// The same, for look-ups on every word.
    known_fast: crate::lexicon::PackedMap<()>,
    /// The words of each robot's id ("worker", "1"), and the roles the
    /// ids begin with ("worker", "scout", and their plurals), for missions
    /// addressed to a robot.
    robot_ids: Vec<Vec<String>>,
    robot_roles: Vec<String>,
    /// Every word of the scenario's names (places, aliases, kinds, object
    /// ids and kinds, door ids): the constitution never reads these as
    /// trigger words.
    name_words: crate::lexicon::PackedMap<()>,
    /// Words that name a place, and words that name a thing (or a being),
    /// for the constitution's "there" and "it" (built on first use).
    reference_words: std::sync::OnceLock<(WordSet, WordSet)>,
}

/// A set of words for look-ups on every token.
pub type WordSet = std::collections::HashSet<String, crate::lexicon::FastHash>;

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl Vocabulary {
    /// Builds the vocabulary of a scenario.
    pub fn from_scenario(s: &Scenario) -> Vocabulary {
        let locations: Vec<Location> = s
            .locations
            .iter()
            .map(|l| Location {
                name: l.name.as_str().to_string(),
                kind: l.kind.to_lowercase(),
                position: [l.pose[0], l.pose[1]],
                aliases: l.aliases.clone(),
            })
            .collect();
        let nearest_of = |p: [f32; 2], only_kind: Option<&str>| -> Option<String> {
            locations
                .iter()
                .filter(|l| only_kind.is_none_or(|k| l.kind == k))
                .min_by(|a, b| dist(a.position, p).total_cmp(&dist(b.position, p)))
                .map(|l| l.name.clone())
        };
        let objects: Vec<Object> = s
            .objects
            .iter()
            .map(|o| {
                let kind = o.kind.to_lowercase();
                let kind_words = name_words(&kind);
                let qualifiers = name_words(o.id.as_str())
                    .into_iter()
                    .filter(|w| !kind_words.contains(w))
                    .collect();
                Object {
                    id: o.id.as_str().to_string(),
                    kind,
                    colour: o.colour.to_lowercase(),
                    position: o.position,
                    graspable: o.graspable,
                    nearest: nearest_of(o.position, None).unwrap_or_default(),
                    room: nearest_of(o.position, Some("room")),
                    qualifiers,
                }
            })
            .collect();
        let doors: Vec<Door> = s
            .doors
            .iter()
            .map(|d| Door {
                id: d.id.as_str().to_string(),
                center: d.center,
                open: d.open,
                nearest: nearest_of(d.center, None).unwrap_or_default(),
                qualifiers: name_words(d.id.as_str())
                    .into_iter()
                    .filter(|w| w != "door")
                    .collect(),
            })
            .collect();

        let mut location_phrases = Vec::new();
        for (i, l) in locations.iter().enumerate() {
            for n in std::iter::once(&l.name).chain(l.aliases.iter()) {
                let w = name_words(n);
                if !w.is_empty() {
                    location_phrases.push((w, i));
                }
            }
        }
        location_phrases.sort_by_key(|(w, _)| std::cmp::Reverse(w.len()));
        let mut object_phrases: Vec<(Vec<String>, usize)> = objects
            .iter()
            .enumerate()
            .map(|(i, o)| (name_words(&o.id), i))
            .filter(|(w, _)| !w.is_empty())
            .collect();
        object_phrases.sort_by_key(|(w, _)| std::cmp::Reverse(w.len()));
        let mut door_phrases: Vec<(Vec<String>, usize)> = doors
            .iter()
            .enumerate()
            .map(|(i, d)| (name_words(&d.id), i))
            .filter(|(w, _)| !w.is_empty())
            .collect();
        door_phrases.sort_by_key(|(w, _)| std::cmp::Reverse(w.len()));

        let mut known: BTreeSet<String> = [
            FILLERS,
            JOINERS,
            URGENT_WORDS,
            VERBS,
            PREPOSITIONS,
            INDEFINITES,
            QUANTIFIERS,
            NUMBER_WORDS,
            PRONOUNS,
            SUPERLATIVES,
            GENERIC_NOUNS,
            COLOURS,
            OTHER_WORDS,
        ]
        .iter()
        .flat_map(|l| l.iter())
        .map(|w| w.to_string())
        .collect();
        // Manner words and phrases, cautions about people and the people
        // they name: the grammar skips them; the constitution reads them.
        known.extend(
            [Class::MannerWords, Class::Living]
                .iter()
                .flat_map(|c| crate::lexicon::words(*c).iter())
                .chain(
                    [Class::MannerPhrases, Class::CautionPhrases]
                        .iter()
                        .flat_map(|c| crate::lexicon::phrases(*c).iter())
                        .flat_map(|p| p.iter()),
                )
                .map(|w| w.to_string()),
        );
        known.insert("but".to_string());
        known.extend(
            templates::TEMPLATES
                .iter()
                .flat_map(|t| t.words.iter())
                .map(|w| w.to_string()),
        );
        for (w, _) in location_phrases
            .iter()
            .chain(object_phrases.iter())
            .chain(door_phrases.iter())
        {
            known.extend(w.iter().cloned());
        }
        for noun in locations
            .iter()
            .map(|l| &l.kind)
            .chain(objects.iter().map(|o| &o.kind))
        {
            for w in name_words(noun) {
                known.extend(plurals(&w));
                known.insert(w);
            }
        }
        known.extend(objects.iter().flat_map(|o| name_words(&o.colour)));
        let mut names: std::collections::HashSet<String, crate::lexicon::FastHash> =
            Default::default();
        for l in &locations {
            names.extend(name_words(&l.name));
            for a in &l.aliases {
                names.extend(name_words(a));
            }
            names.extend(name_words(&l.kind));
        }
        for o in &objects {
            names.extend(name_words(&o.id));
            names.extend(name_words(&o.kind));
        }
        for d in &doors {
            names.extend(name_words(&d.id));
        }
        let robot_ids: Vec<Vec<String>> =
            s.robots.iter().map(|r| name_words(r.id.as_str())).collect();
        let mut robot_roles: Vec<String> = robot_ids
            .iter()
            .filter_map(|w| w.first().cloned())
            .collect();
        // ("workers" too.)
        let role_plurals: Vec<String> = robot_roles.iter().flat_map(|r| plurals(r)).collect();
        robot_roles.extend(role_plurals);
        robot_roles.sort();
        robot_roles.dedup();
        Vocabulary {
            robot_ids,
            robot_roles,
            reference_words: std::sync::OnceLock::new(),
            name_words: crate::lexicon::PackedMap::new(names.iter().map(|w| (w.as_str(), ()))),
            known_fast: crate::lexicon::PackedMap::new(known.iter().map(|w| (w.as_str(), ()))),
            dock: s.battery.dock.as_str().to_string(),
            locations,
            objects,
            doors,
            location_phrases,
            object_phrases,
            door_phrases,
            known,
        }
    }

    /// The length of a reference to robots at word `i`, if there is one:
    /// a robot's id ("worker 1"), a role with or without "the" ("the
    /// scout", "workers"), "robot 2", or the whole fleet ("all robots",
    /// "everyone", "team").
    pub fn robot_ref(&self, toks: &[String], i: usize) -> Option<usize> {
        let at = |j: usize| toks.get(j).map(String::as_str);
        let the = usize::from(matches!(at(i), Some("the" | "all")));
        let j = i + the;
        if let Some(id) = self.robot_ids.iter().find(|id| {
            id.iter()
                .enumerate()
                .all(|(k, w)| at(j + k) == Some(w.as_str()))
        }) {
            return Some(the + id.len());
        }
        let w = at(j)?;
        let role = self.robot_roles.iter().any(|r| r == w);
        let robot = matches!(w, "robot" | "robots" | "bot" | "bots");
        let number = at(j + 1).is_some_and(|n| n.bytes().all(|b| b.is_ascii_digit()));
        if robot && number {
            return Some(the + 2);
        }
        if role || (robot && the == 1) {
            return Some(the + 1);
        }
        if the == 0 && matches!(w, "everyone" | "everybody" | "team" | "robots" | "fleet") {
            return Some(1);
        }
        if w == "all" && matches!(at(j + 1), Some("robots" | "of")) {
            return Some(if at(j + 1) == Some("of") { 3 } else { 2 });
        }
        None
    }

    /// Words that name a place, and words that name a thing or a being:
    /// what "there" and "it" need named before them.
    pub fn reference_words(&self) -> &(WordSet, WordSet) {
        self.reference_words.get_or_init(|| {
            let mut place_words = WordSet::default();
            for l in &self.locations {
                place_words.extend(name_words(&l.name));
                for a in &l.aliases {
                    place_words.extend(name_words(a));
                }
                for k in name_words(&l.kind) {
                    place_words.extend(plurals(&k));
                    place_words.insert(k);
                }
            }
            place_words.extend(["home", "base", "dock"].map(String::from));
            place_words.retain(|w| {
                w.chars().count() > 1 && number(w).is_none() && !FILLERS.contains(&w.as_str())
            });
            let mut thing_words: WordSet = GENERIC_NOUNS.iter().map(|w| w.to_string()).collect();
            for o in &self.objects {
                thing_words.extend(name_words(&o.id));
                for k in name_words(&o.kind) {
                    thing_words.extend(plurals(&k));
                    thing_words.insert(k);
                }
            }
            for d in &self.doors {
                thing_words.extend(name_words(&d.id));
            }
            thing_words.extend(
                ["door", "doors", "parts", "products", "items", "inventory"].map(String::from),
            );
            thing_words.retain(|w| w.chars().count() > 1 && number(w).is_none());
            thing_words.extend(
                crate::lexicon::words(Class::Living)
                    .iter()
                    .map(|w| w.to_string()),
            );
            (place_words, thing_words)
        })
    }

    /// Every word of the scenario's names (see the field).
    pub fn scenario_words(&self) -> &crate::lexicon::PackedMap<()> {
        &self.name_words
    }

    /// The scenario's places, in file order.
    pub fn locations(&self) -> &[Location] {
        &self.locations
    }

    /// The scenario's objects, in file order.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The scenario's doors, in file order.
    pub fn doors(&self) -> &[Door] {
        &self.doors
    }

    /// Name of the charging dock (`battery.dock`).
    pub fn dock(&self) -> &str {
        &self.dock
    }

    /// The location named `name`, or having it as an alias (any case,
    /// hyphens or spaces).
    pub fn location(&self, name: &str) -> Option<&Location> {
        if let Some(l) = self.locations.iter().find(|l| l.name == name) {
            return Some(l);
        }
        let w = name_words(name);
        self.location_phrases
            .iter()
            .find(|(p, _)| *p == w)
            .map(|(_, i)| &self.locations[*i])
    }

    /// The object with id `id`.
    pub fn object(&self, id: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// The door with id `id`.
    pub fn door(&self, id: &str) -> Option<&Door> {
        self.doors.iter().find(|d| d.id == id)
    }

    /// Index of the location named `name` (canonical name only).
    pub(crate) fn location_index(&self, name: &str) -> Option<usize> {
        self.locations.iter().position(|l| l.name == name)
    }

    /// Index of the dock location.
    pub(crate) fn dock_index(&self) -> Option<usize> {
        self.location_index(&self.dock)
    }

    /// The longest location name or alias that `words` starts with:
    /// `(location index, words used)`.
    pub(crate) fn match_location(&self, words: &[&str]) -> Option<(usize, usize)> {
        longest(&self.location_phrases, words)
    }

    /// The longest object id that `words` starts with.
    pub(crate) fn match_object(&self, words: &[&str]) -> Option<(usize, usize)> {
        longest(&self.object_phrases, words)
    }

    /// The longest door id that `words` starts with.
    pub(crate) fn match_door(&self, words: &[&str]) -> Option<(usize, usize)> {
        longest(&self.door_phrases, words)
    }

    /// The object kind a word names, singular or plural: `(kind, plural)`.
    pub(crate) fn object_kind(&self, word: &str) -> Option<(String, bool)> {
        if self.objects.iter().any(|o| o.kind == word) {
            return Some((word.to_string(), false));
        }
        // Every plural form `singulars` undoes ends in "s".
        if !word.ends_with('s') {
            return None;
        }
        singulars(word)
            .into_iter()
            .find(|s| self.objects.iter().any(|o| &o.kind == s))
            .map(|s| (s, true))
    }

    /// The location kind a word names, singular or plural: `(kind, plural)`.
    pub(crate) fn location_kind(&self, word: &str) -> Option<(String, bool)> {
        if self.locations.iter().any(|l| l.kind == word) {
            return Some((word.to_string(), false));
        }
        if !word.ends_with('s') {
            return None;
        }
        singulars(word)
            .into_iter()
            .find(|s| self.locations.iter().any(|l| &l.kind == s))
            .map(|s| (s, true))
    }

    /// True when `word` can describe an object: a colour, or a word of an
    /// object id beyond its kind ("heavy", "1").
    pub(crate) fn is_object_adjective(&self, word: &str) -> bool {
        COLOURS.contains(&word)
            || self
                .objects
                .iter()
                .any(|o| same_colour(&o.colour, word) || o.qualifiers.iter().any(|q| q == word))
    }

    /// True when `word` qualifies a door ("exit" in "the exit door").
    pub(crate) fn is_door_qualifier(&self, word: &str) -> bool {
        self.doors
            .iter()
            .any(|d| d.qualifiers.iter().any(|q| q == word))
    }

    /// The nearest location of all (or of `kind`) to a point.
    pub(crate) fn nearest_location(&self, p: [f32; 2], kind: Option<&str>) -> Option<usize> {
        self.locations
            .iter()
            .enumerate()
            .filter(|(_, l)| kind.is_none_or(|k| l.kind == k))
            .min_by(|(_, a), (_, b)| dist(a.position, p).total_cmp(&dist(b.position, p)))
            .map(|(i, _)| i)
    }

    /// True when object `o` is at (or in) location `l`: `l` is the
    /// location nearest to it, or `l` is a room and the nearest room.
    pub(crate) fn object_is_at(&self, o: usize, l: usize) -> bool {
        let (obj, loc) = (&self.objects[o], &self.locations[l]);
        obj.nearest == loc.name || (loc.kind == "room" && obj.room.as_deref() == Some(&loc.name))
    }

    /// Distance from an object to a location.
    pub(crate) fn object_distance(&self, o: usize, l: usize) -> f32 {
        dist(self.objects[o].position, self.locations[l].position)
    }

    /// Distance between two locations.
    pub(crate) fn location_distance(&self, a: usize, b: usize) -> f32 {
        dist(self.locations[a].position, self.locations[b].position)
    }

    /// "red cup near table (27.3, 17.7)".
    pub fn describe_object(&self, o: &Object) -> String {
        format!(
            "{} {} near {} ({:.1}, {:.1}){}",
            o.colour,
            o.kind,
            o.nearest,
            o.position[0],
            o.position[1],
            if o.graspable { "" } else { ", not graspable" }
        )
    }

    /// "shelf at (9.0, 6.0), also \"shelf b\", \"rack b\"".
    pub fn describe_location(&self, l: &Location) -> String {
        let mut s = format!("{} at ({:.1}, {:.1})", l.kind, l.position[0], l.position[1]);
        if !l.aliases.is_empty() {
            let a: Vec<String> = l.aliases.iter().map(|a| format!("{a:?}")).collect();
            s.push_str(&format!(", also {}", a.join(", ")));
        }
        s
    }

    /// "door near exit (30.0, 10.0), closed".
    pub fn describe_door(&self, d: &Door) -> String {
        format!(
            "door near {} ({:.1}, {:.1}), {}",
            d.nearest,
            d.center[0],
            d.center[1],
            if d.open { "open" } else { "closed" }
        )
    }

    /// True when the parser understands `word` (as [`words`] splits it).
    pub fn is_known(&self, word: &str) -> bool {
        self.known_fast.contains(word) || number(word).is_some()
    }

    /// Every word the parser understands, sorted.
    pub fn known_words(&self) -> impl Iterator<Item = &str> {
        self.known.iter().map(|s| s.as_str())
    }

    /// Up to three known words closest to `word` in spelling (best first),
    /// for the `unknown_word` error.
    pub fn suggest(&self, word: &str) -> Vec<String> {
        if word.chars().count() > 40 {
            return Vec::new();
        }
        let mut scored: Vec<(f64, &str)> = self
            .known
            .iter()
            .filter(|k| k.chars().count() >= 2 && number(k).is_none())
            .map(|k| {
                let lev = strsim::normalized_damerau_levenshtein(word, k);
                let jw = strsim::jaro_winkler(word, k);
                (lev, jw, k.as_str())
            })
            .filter(|(lev, jw, _)| *lev >= 0.6 || *jw >= 0.92)
            .map(|(lev, jw, k)| (lev + jw / 10.0, k))
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
        scored
            .into_iter()
            .take(3)
            .map(|(_, k)| k.to_string())
            .collect()
    }
}

/// Longest phrase of `phrases` (sorted longest first) that `words` starts with.
fn longest(phrases: &[(Vec<String>, usize)], words: &[&str]) -> Option<(usize, usize)> {
    phrases
        .iter()
        .find(|(p, _)| p.len() <= words.len() && p.iter().zip(words).all(|(a, b)| a == b))
        .map(|(p, i)| (*i, p.len()))
}

#[cfg(test)]
mod tests;
