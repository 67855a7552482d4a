//! Fuzzing with proptest: the scene parser and the stability LP never panic
//! or hang; every outcome is a status or an error. `PROPTEST_CASES=100000
//! cargo test -p gm-core --test fuzz --release` runs it longer.

use gm_core::assess::assess;
use gm_core::math::{Real, vector};
use gm_core::stability::{Contact, Mode, Solver, StabilityStatus, stability_margin};
use gm_core::{Error, Scene};
use proptest::prelude::*;

const EXAMPLE: &str = include_str!("../examples/slide-tumble-slide.toml");

/// Numbers a scene might hold, good and bad.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-20.0..20.0f64).prop_map(|v| format!("{v:.3}")),
        (-5i64..10).prop_map(|v| v.to_string()),
        Just("0.0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("1e-308".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
    ]
}

/// The example with one number replaced, a span deleted or junk inserted.
fn mutated_scene() -> impl Strategy<Value = String> {
    let len = EXAMPLE.len();
    prop_oneof![
        (0..200usize, number()).prop_map(|(k, v)| {
            // Replace the k-th number of the file.
            let mut count = 0;
            let mut out = String::new();
            let mut rest = EXAMPLE;
            while let Some(pos) = rest.find(|c: char| c.is_ascii_digit()) {
                let end = rest[pos..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                    .map_or(rest.len(), |e| pos + e);
                out.push_str(&rest[..pos]);
                out.push_str(if count == k % 120 {
                    &v
                } else {
                    &rest[pos..end]
                });
                count += 1;
                rest = &rest[end..];
            }
            out + rest
        }),
        (0..len, 0..40usize).prop_map(move |(a, n)| {
            let a = EXAMPLE.floor_char_boundary(a);
            let b = EXAMPLE.floor_char_boundary((a + n).min(len));
            format!("{}{}", &EXAMPLE[..a], &EXAMPLE[b..])
        }),
        (0..len, "[ -~\n]{0,12}").prop_map(|(a, junk)| {
            let a = EXAMPLE.floor_char_boundary(a);
            format!("{}{junk}{}", &EXAMPLE[..a], &EXAMPLE[a..])
        }),
    ]
}

proptest! {
    #[test]
    fn the_parser_returns_a_scene_or_an_error(text in mutated_scene(), theta in -180.0..180.0f64, u in 0.0..12.0f64) {
        match Scene::from_toml_str(&text) {
            Ok(scene) => {
                // A scene that parses can be queried anywhere without panicking.
                for (i, st) in scene.states().iter().enumerate() {
                    let q = st.lattice_coords(st.lattice_size() - 1);
                    let q = gm_core::contact::Coords { theta: if st.axes().is_empty() { q.theta } else { theta }, ..q };
                    let fingers: Vec<Real> = (0..scene.world().fingers().count()).map(|j| u + j as Real).collect();
                    let a = assess(&scene, i, &q, &fingers, None, &Solver::default());
                    prop_assert!(a.d.is_none_or(|d| d.is_finite()));
                }
            }
            Err(Error::Scene(e)) => prop_assert!(!e.reason.is_empty()),
            Err(other) => prop_assert!(false, "unexpected error kind: {other}"),
        }
    }

    #[test]
    fn the_lp_returns_a_status_for_any_contacts(
        contacts in prop::collection::vec(
            (
                (-1e3..1e3f64, -1e3..1e3f64),
                (-1.0..1.0f64, -1.0..1.0f64),
                prop_oneof![Just(0.0), 0.0..2.0f64],
                prop_oneof![Just(1e-9), 1e-3..1e3f64],
                prop_oneof![Just(0.0), Just(1.0), Just(-1.0)],
            ),
            0..7,
        ),
        weight in prop_oneof![Just(1e-9), 1e-3..1e3f64],
    ) {
        let contacts: Vec<Contact> = contacts
            .into_iter()
            .map(|((x, y), (nx, ny), mu, fmax, slide)| Contact {
                point: vector(x, y),
                normal: vector(nx, ny).normalize_or(vector(0.0, 1.0)),
                mu,
                fmax,
                mode: if slide == 0.0 { Mode::Stick } else { Mode::Slide { sigma: slide } },
            })
            .collect();
        let m = stability_margin(&contacts, vector(0.0, 0.0), weight, true);
        match m.status {
            StabilityStatus::Stable => prop_assert!(m.d.unwrap() > 0.0),
            StabilityStatus::Unstable => prop_assert!(m.d.unwrap() <= 0.0),
            StabilityStatus::NoEquilibrium | StabilityStatus::SolverFailed => prop_assert!(m.d.is_none()),
            StabilityStatus::InvalidGeometry => prop_assert!(false, "the LP never judges geometry"),
        }
    }
}
