//! What `gm check`, `gm states` and `gm plan` print, as data first and text
//! second, so that every front end shows the same.
//!
//! Each command has a typed report that serialises with serde:
//! [`CheckReport`] (a scene validated and sized), [`StatesReport`] (its
//! contact states before planning) and [`PlanReport`] (a plan's outcome and
//! statistics). Their `Display` is the text the command prints, line for
//! line; numbers in it go through [`number`].

mod check;
mod plan;
mod states;

pub use check::{
    AxisReport, CheckMemory, CheckReport, CheckState, Elaboration, FingerSummary, InvalidEndpoint,
    NearMissReport, ObjectSummary,
};
pub use plan::{ContactStatesSummary, PlanReport, process_peak_bytes};
pub use states::{HandState, StatesReport};

use crate::math::Real;
pub use crate::math::number;

/// A coordinate's span in words: `theta -90 to 0` or `slide 2`.
fn span_text(name: &str, [lo, hi]: [Real; 2]) -> String {
    if lo == hi {
        format!("{name} {}", number(lo))
    } else {
        format!("{name} {} to {}", number(lo), number(hi))
    }
}

/// `1 lattice point`, `31 lattice points`.
fn points_text(n: usize) -> String {
    format!("{n} lattice point{}", if n == 1 { "" } else { "s" })
}

/// The names joined by commas, or that none holds the pose.
fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "no state holds it".to_string()
    } else {
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(0.5), "0.5");
        assert_eq!(number(2.0), "2");
        assert_eq!(number(-0.0000000000058116853330137774), "0");
        assert_eq!(number(14.4775123456), "14.477512");
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(Real::NAN), "NaN");
    }

    const TUMBLING: &str = include_str!("../../../../examples/tumbling.toml");
    const BOOK: &str = include_str!("../../../../examples/book.toml");

    #[test]
    fn a_long_first_attempt_without_a_plan_points_to_the_bounded_search() {
        // `book`'s first attempt (its paths' 4 states) has no valid start;
        // the second, with the start's and goal's states, plans.
        let scene = crate::Scene::from_toml_str(BOOK).unwrap();
        let plan = crate::Planner::new(&scene).plan().unwrap();
        let attempts = &plan.contact_states.as_ref().unwrap().attempts;
        assert_eq!(attempts.len(), 2, "{attempts:?}");
        let with = |search: &str, earlier: Real| {
            let mut report = PlanReport::of(&plan, None);
            report.stats.search = search.to_string();
            report
                .stats
                .seconds
                .insert("earlier_attempts".to_string(), earlier);
            report.to_string()
        };
        let text = with("optimal", 2.0);
        assert!(
            text.contains("note: 2.0 s went to attempts that held no plan, the first over the paths' 4 states alone; planner.search = \"bounded\""),
            "{text}"
        );
        assert!(!with("optimal", 0.1).contains("note:"));
        assert!(!with("bounded", 2.0).contains("note:"));
    }

    #[test]
    fn a_long_list_of_contact_paths_is_cut_short_in_the_text() {
        let scene = crate::Scene::from_toml_str(BOOK).unwrap();
        let plan = crate::Planner::new(&scene).plan().unwrap();
        let mut report = PlanReport::of(&plan, None);
        let cs = report.contact_states.as_ref().unwrap();
        assert!(cs.paths.len() < 12, "{:?}", cs.paths);
        assert!(!report.to_string().contains("more in the plan file"));
        let cs = report.contact_states.as_mut().unwrap();
        cs.paths = (0..300)
            .map(|i| vec![format!("s{i}"), "t".into()])
            .collect();
        let text = report.to_string();
        assert!(text.contains("s0 > t | s1 > t"), "{text}");
        assert!(
            text.contains("s11 > t | 288 more in the plan file's contact_states.paths)"),
            "{text}"
        );
        assert!(!text.contains("s12 > t"), "{text}");
    }

    #[test]
    fn reports_round_trip_through_json_and_keep_their_text() {
        let scene = crate::Scene::from_toml_str(TUMBLING).unwrap();
        let check = CheckReport::of(&scene, "tumbling.toml").unwrap();
        let json = serde_json::to_string(&check).unwrap();
        let back: CheckReport = serde_json::from_str(&json).unwrap();
        assert_eq!(back, check);
        assert_eq!(back.to_string(), check.to_string());
        assert!(check.to_string().starts_with("tumbling.toml: ok\n"));
        // Every line ends in a newline, none is empty.
        let text = check.to_string();
        assert!(text.ends_with('\n') && !text.contains("\n\n"), "{text}");
        let states = StatesReport::of(&scene, "tumbling.toml");
        assert!(states.graph().is_none());
        let back: StatesReport =
            serde_json::from_str(&serde_json::to_string(&states).unwrap()).unwrap();
        assert_eq!(back.to_string(), states.to_string());
        // Over the memory budget: the partial report and the error.
        let tight = scene
            .with_overrides(&[("planner.max_memory".into(), "1000".into())])
            .unwrap();
        let (partial, error) = CheckReport::partial(&tight, "t");
        assert!(partial.memory.is_none() && error.is_some());
        assert!(CheckReport::of(&tight, "t").is_err());
    }
}
