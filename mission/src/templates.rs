//! The fleet mission templates of BRIEF.md (warehouse organize and
//! inventory, manufacturing assemble and inspect): which words call each
//! one up, which words it understands, and the three-task chain it expands
//! into, each task depending on the one before, with BRIEF.md's capability
//! and priority.
//!
//! Every template task is executed as an `inspect` at a site of the
//! scenario (a robot with the task's capability goes there and does its
//! work on the spot), because `inspect` is the one action whose target is a
//! place rather than a named object. The site is resolved from the
//! scenario by [`Site::resolve`]; a place the mission names ("… at the
//! inspection bay") replaces the site of the template's first task and of
//! every task sharing that site. `docs/missions.md` lists the DAGs.

use crate::lexicon::{Class, Words};
use crate::vocab::{name_words, Vocabulary};
use flotilla_protocol::alloc::Capability;

/// Where a template task happens, resolved per scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Site {
    /// Where the goods are: the first location of kind `shelf`.
    Storage,
    /// The work cell: the location whose name or alias says "inspection",
    /// else the first of kind `station`.
    Inspection,
    /// Where shipments are made up: the location whose name or alias says
    /// "shipping" or "packing", else the first of kind `station`.
    Shipping,
}

impl Site {
    /// The location name this site is in `vocab`; the dock when the
    /// scenario has nothing fitting (the dock always exists).
    pub fn resolve(self, vocab: &Vocabulary) -> String {
        let says = |words: &[&str]| {
            vocab
                .locations()
                .iter()
                .find(|l| {
                    std::iter::once(&l.name)
                        .chain(l.aliases.iter())
                        .any(|n| name_words(n).iter().any(|w| words.contains(&w.as_str())))
                })
                .map(|l| l.name.clone())
        };
        let of_kind = |kind: &str| {
            vocab
                .locations()
                .iter()
                .find(|l| l.kind == kind)
                .map(|l| l.name.clone())
        };
        let found = match self {
            Site::Storage => of_kind("shelf"),
            Site::Inspection => says(&["inspection"]).or_else(|| of_kind("station")),
            Site::Shipping => says(&["shipping", "packing"]).or_else(|| of_kind("station")),
        };
        found.unwrap_or_else(|| vocab.dock().to_string())
    }
}

/// One task of a template.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TemplateTask {
    /// What the task is ("sort inventory").
    pub title: &'static str,
    /// The capability BRIEF.md gives the task.
    pub capability: Capability,
    /// 1 (lowest) to 10.
    pub priority: u8,
    /// Where it is done.
    pub site: Site,
}

/// A fleet mission template.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Template {
    /// `domain/mission`, what [`crate::parser::Plan::template`] carries.
    pub name: &'static str,
    /// A mission text that calls it up.
    pub example: &'static str,
    /// The tasks, in order; each depends on the one before.
    pub tasks: &'static [TemplateTask],
    /// Every word a clause of this template may use (its trigger verbs
    /// included); the parser refuses others.
    pub words: &'static [&'static str],
}

const fn task(
    title: &'static str,
    capability: Capability,
    priority: u8,
    site: Site,
) -> TemplateTask {
    TemplateTask {
        title,
        capability,
        priority,
        site,
    }
}

/// warehouse / organize.
pub const ORGANIZE: Template = Template {
    name: "warehouse/organize",
    example:
        "Organize the warehouse inventory by priority and prepare high-priority items for shipping",
    tasks: &[
        task(
            "sort inventory",
            Capability::ObjectManipulation,
            8,
            Site::Storage,
        ),
        task(
            "update inventory records",
            Capability::TechnicalAnalysis,
            6,
            Site::Inspection,
        ),
        task(
            "prepare priority items for shipping",
            Capability::ObjectManipulation,
            9,
            Site::Shipping,
        ),
    ],
    words: &[
        "shelves",
        "racks",
        "everything",
        "stuff",
        "things",
        "out",
        "up",
        "prep",
        "organize",
        "organise",
        "reorganize",
        "reorganise",
        "sort",
        "arrange",
        "prepare",
        "order",
        "warehouse",
        "inventory",
        "stock",
        "items",
        "item",
        "goods",
        "products",
        "orders",
        "by",
        "priority",
        "priorities",
        "high",
        "highest",
        "top",
        "urgent",
        "important",
        "and",
        "for",
        "shipping",
        "shipment",
        "shipments",
        "dispatch",
        "all",
        "of",
        "a",
        "an",
    ],
};

/// warehouse / inventory.
pub const INVENTORY: Template = Template {
    name: "warehouse/inventory",
    example: "Take inventory of the warehouse",
    tasks: &[
        task(
            "scan and catalog items",
            Capability::EnvironmentMapping,
            7,
            Site::Storage,
        ),
        task(
            "quality inspection",
            Capability::QualityAssessment,
            8,
            Site::Inspection,
        ),
        task(
            "inventory report",
            Capability::TechnicalAnalysis,
            5,
            Site::Inspection,
        ),
    ],
    words: &[
        "everything",
        "stuff",
        "things",
        "list",
        "audit",
        "inventory",
        "stocktake",
        "catalog",
        "catalogue",
        "count",
        "take",
        "do",
        "run",
        "perform",
        "make",
        "conduct",
        "start",
        "scan",
        "check",
        "audit",
        "inspect",
        "and",
        "stock",
        "items",
        "item",
        "goods",
        "products",
        "warehouse",
        "full",
        "complete",
        "quality",
        "inspection",
        "report",
        "records",
        "record",
        "update",
        "all",
        "of",
        "a",
        "an",
        "with",
    ],
};

/// manufacturing / assemble.
pub const ASSEMBLE: Template = Template {
    name: "manufacturing/assemble",
    example: "Assemble the parts and inspect the products",
    tasks: &[
        task(
            "fetch parts",
            Capability::ObjectManipulation,
            7,
            Site::Storage,
        ),
        task(
            "precision assembly",
            Capability::PrecisionManipulation,
            9,
            Site::Inspection,
        ),
        task(
            "inspect products",
            Capability::QualityAssessment,
            8,
            Site::Inspection,
        ),
    ],
    words: &[
        "do",
        "assemble",
        "build",
        "manufacture",
        "produce",
        "parts",
        "part",
        "components",
        "component",
        "products",
        "product",
        "assembly",
        "assemblies",
        "units",
        "unit",
        "precision",
        "new",
        "and",
        "inspect",
        "check",
        "fetch",
        "the",
        "a",
        "an",
        "all",
        "of",
    ],
};

/// manufacturing / inspect.
pub const INSPECT: Template = Template {
    name: "manufacturing/inspect",
    example: "Run a visual inspection of the products",
    tasks: &[
        task(
            "visual inspection",
            Capability::AnomalyDetection,
            8,
            Site::Inspection,
        ),
        task(
            "measurement check",
            Capability::PrecisionManipulation,
            9,
            Site::Inspection,
        ),
        task(
            "document results",
            Capability::TechnicalAnalysis,
            6,
            Site::Inspection,
        ),
    ],
    words: &[
        "inspect",
        "check",
        "examine",
        "scan",
        "run",
        "do",
        "perform",
        "conduct",
        "start",
        "products",
        "product",
        "production",
        "manufacturing",
        "manufactured",
        "finished",
        "line",
        "assembly",
        "assemblies",
        "parts",
        "visual",
        "visually",
        "inspection",
        "measurement",
        "measurements",
        "measure",
        "document",
        "results",
        "quality",
        "defects",
        "anomalies",
        "goods",
        "units",
        "unit",
        "batch",
        "batches",
        "output",
        "and",
        "for",
        "of",
        "all",
        "a",
        "an",
    ],
};

/// Every template.
pub const TEMPLATES: &[Template] = &[ORGANIZE, INVENTORY, ASSEMBLE, INSPECT];

/// The template called `name` (`"warehouse/organize"`…).
pub fn by_name(name: &str) -> Option<&'static Template> {
    TEMPLATES.iter().find(|t| t.name == name)
}

/// The template a clause calls up, from its first words (filler words
/// already left out). Plain verbs that a template shares ("inspect",
/// "scan", "take", "check") call it up only with one of its nouns:
/// "inspect the products", "take inventory", "scan and catalog".
pub fn trigger(words: &[&str]) -> Option<&'static Template> {
    let w0 = *words.first()?;
    // The next words, skipping articles.
    let mut rest = words[1..]
        .iter()
        .copied()
        .filter(|w| !matches!(*w, "a" | "an" | "all" | "every" | "each" | "some"));
    let w1 = rest.next().unwrap_or("");
    let w2 = rest.next().unwrap_or("");
    const MANUFACTURING_NOUNS: &Words = &Words(Class::ManufacturingNouns);
    const INVENTORY_NOUNS: &Words = &Words(Class::InventoryNouns);
    match w0 {
        "organize" | "organise" | "reorganize" | "reorganise" | "sort" | "arrange" | "prepare" => {
            Some(&TEMPLATES[0])
        }
        "inventory" | "stocktake" | "catalog" | "catalogue" => Some(&TEMPLATES[1]),
        "assemble" | "build" | "manufacture" | "produce" => Some(&TEMPLATES[2]),
        "take" | "do" | "make" | "count" | "audit" if INVENTORY_NOUNS.contains(&w1) => {
            Some(&TEMPLATES[1])
        }
        "measure" => Some(&TEMPLATES[3]),
        "run" | "perform" | "conduct" | "start" | "do" => match w1 {
            "inventory" | "stocktake" | "audit" | "count" | "catalogue" | "catalog" => {
                Some(&TEMPLATES[1])
            }
            "assembly" => Some(&TEMPLATES[2]),
            "visual" | "inspection" | "quality" | "measurement" => Some(&TEMPLATES[3]),
            _ => None,
        },
        "scan" if w1 == "and" && matches!(w2, "catalog" | "catalogue") => Some(&TEMPLATES[1]),
        "scan" | "check" | "inspect" | "examine" if MANUFACTURING_NOUNS.contains(&w1) => {
            Some(&TEMPLATES[3])
        }
        "scan" | "check" | "inspect" if INVENTORY_NOUNS.contains(&w1) => Some(&TEMPLATES[1]),
        _ => None,
    }
}

impl Template {
    /// The tasks with their sites resolved in `vocab`; `site` (a location
    /// name the mission gave) replaces the site of the first task and of
    /// every task sharing it.
    pub fn expand(&self, vocab: &Vocabulary, site: Option<&str>) -> Vec<(TemplateTask, String)> {
        let first = self.tasks.first().map(|t| t.site);
        self.tasks
            .iter()
            .map(|t| {
                let at = match site {
                    Some(s) if Some(t.site) == first => s.to_string(),
                    _ => t.site.resolve(vocab),
                };
                (*t, at)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::scenario::Scenario;

    fn warehouse() -> Vocabulary {
        let text = include_str!("../../sim-world/scenarios/warehouse.json");
        Vocabulary::from_scenario(&Scenario::from_json(text).expect("warehouse.json parses"))
    }

    #[test]
    fn templates_match_brief_capabilities_and_priorities() {
        let got: Vec<Vec<(Capability, u8)>> = TEMPLATES
            .iter()
            .map(|t| t.tasks.iter().map(|k| (k.capability, k.priority)).collect())
            .collect();
        use Capability::*;
        assert_eq!(
            got,
            vec![
                vec![
                    (ObjectManipulation, 8),
                    (TechnicalAnalysis, 6),
                    (ObjectManipulation, 9)
                ],
                vec![
                    (EnvironmentMapping, 7),
                    (QualityAssessment, 8),
                    (TechnicalAnalysis, 5)
                ],
                vec![
                    (ObjectManipulation, 7),
                    (PrecisionManipulation, 9),
                    (QualityAssessment, 8)
                ],
                vec![
                    (AnomalyDetection, 8),
                    (PrecisionManipulation, 9),
                    (TechnicalAnalysis, 6)
                ],
            ]
        );
    }

    #[test]
    fn every_trigger_word_is_a_template_word() {
        for t in TEMPLATES {
            let w = crate::vocab::words(t.example);
            let w: Vec<&str> = w
                .iter()
                .map(String::as_str)
                .filter(|w| !crate::vocab::FILLERS.contains(w))
                .collect();
            assert_eq!(trigger(&w).map(|x| x.name), Some(t.name), "{}", t.example);
            for word in &w {
                assert!(
                    t.words.contains(word),
                    "{word} of {:?} is not a word of {}",
                    t.example,
                    t.name
                );
            }
        }
    }

    #[test]
    fn plain_verbs_need_a_template_noun() {
        assert_eq!(trigger(&["inspect", "shelf", "b"]), None);
        assert_eq!(trigger(&["take", "cup"]), None);
        assert_eq!(
            trigger(&["inspect", "products"]).map(|t| t.name),
            Some("manufacturing/inspect")
        );
        assert_eq!(
            trigger(&["take", "inventory"]).map(|t| t.name),
            Some("warehouse/inventory")
        );
        assert_eq!(
            trigger(&["scan", "and", "catalog"]).map(|t| t.name),
            Some("warehouse/inventory")
        );
        assert_eq!(
            trigger(&["do", "a", "visual", "inspection"]).map(|t| t.name),
            Some("manufacturing/inspect")
        );
        assert_eq!(trigger(&[]), None);
    }

    #[test]
    fn sites_resolve_from_the_scenario() {
        let v = warehouse();
        assert_eq!(Site::Storage.resolve(&v), "shelf-a");
        assert_eq!(Site::Inspection.resolve(&v), "inspection-bay");
        assert_eq!(Site::Shipping.resolve(&v), "packing-station");
        let sites: Vec<String> = ORGANIZE
            .expand(&v, None)
            .into_iter()
            .map(|(_, s)| s)
            .collect();
        assert_eq!(sites, ["shelf-a", "inspection-bay", "packing-station"]);
        let sites: Vec<String> = INSPECT
            .expand(&v, Some("kitchen"))
            .into_iter()
            .map(|(_, s)| s)
            .collect();
        assert_eq!(sites, ["kitchen", "kitchen", "kitchen"]);
        let sites: Vec<String> = ASSEMBLE
            .expand(&v, Some("shelf-c"))
            .into_iter()
            .map(|(_, s)| s)
            .collect();
        assert_eq!(sites, ["shelf-c", "inspection-bay", "inspection-bay"]);
    }

    #[test]
    fn by_name_finds_each() {
        for t in TEMPLATES {
            assert_eq!(by_name(t.name), Some(t));
        }
        assert_eq!(by_name("warehouse/dance"), None);
    }

    #[test]
    fn operators_words_for_the_templates_call_them_up() {
        let name = |w: &[&str]| trigger(w).map(|t| t.name);
        assert_eq!(name(&["measure", "parts"]), Some("manufacturing/inspect"));
        assert_eq!(name(&["do", "an", "audit"]), Some("warehouse/inventory"));
        assert_eq!(name(&["do", "assembly"]), Some("manufacturing/assemble"));
        assert_eq!(
            name(&["check", "all", "products"]),
            Some("manufacturing/inspect")
        );
        assert_eq!(name(&["check", "all", "shelves"]), None);
    }
}
