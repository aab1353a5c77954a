//! Tests of `lexicon`.

use super::*;

#[test]
fn the_shipped_lexicon_loads_with_every_class_once() {
    let lex = parse(LEXICON_JSON).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(lex.len(), ALL.len());
    // `get` indexes by the discriminant: ALL is in declaration order.
    for (i, c) in ALL.iter().enumerate() {
        assert_eq!(*c as usize, i, "{c:?} out of order in ALL");
    }
    assert_eq!(get().len(), ALL.len());
    for c in ALL {
        let l = &lex[c];
        assert!(!l.doc.is_empty(), "{c:?} says nothing about itself");
        assert!(
            [
                "constitution",
                "vocab",
                "parser",
                "tokens",
                "templates",
                "normalize"
            ]
            .contains(&l.read_by),
            "{c:?} read by {}",
            l.read_by
        );
        assert!(
            !l.words.is_empty() || !l.phrases.is_empty() || !l.rewrites.is_empty(),
            "{c:?} is empty"
        );
    }
    // Order is kept: numbers are read by position.
    assert_eq!(&words(Class::NumberWords)[..3], ["one", "two", "three"]);
    assert!(classes_of("hit").contains(&Class::ViolentVerbs));
    assert!(classes_of("go").contains(&Class::Verbs));
}

#[test]
fn a_malformed_lexicon_is_refused_with_the_reason() {
    let bad = LEXICON_JSON.replacen("\"hit\"", "\"Hit Me\"", 1);
    assert!(matches!(
        parse(&bad),
        Err(LexiconError::Word(Class::ViolentVerbs, _))
    ));
    let dup = LEXICON_JSON.replacen("\"hit\"", "\"strike\"", 1);
    assert!(matches!(
        parse(&dup),
        Err(LexiconError::Duplicate(Class::ViolentVerbs, _))
    ));
    let gone = LEXICON_JSON.replacen("\"class\": \"violent_verbs\"", "\"class\": \"living\"", 1);
    assert!(matches!(
        parse(&gone),
        Err(LexiconError::Twice(Class::Living))
    ));
    let other = LEXICON_JSON.replacen("\"version\": 1", "\"version\": 9", 1);
    assert!(matches!(parse(&other), Err(LexiconError::Format(_, 9))));
    assert!(matches!(parse("{"), Err(LexiconError::Parse(_))));
}
