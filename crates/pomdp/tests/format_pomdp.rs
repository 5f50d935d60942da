//! The `.pomdp` reader and writer: every form of the format, errors with positions, round trips, and no
//! panic on arbitrary input.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_pomdp::format::{ParseOptions, load_pomdp_str, read_pomdp_str};
use hri_pomdp::{Belief, Error, Pomdp, PomdpBuilder, Space};
use proptest::prelude::*;

const PREAMBLE: &str = "discount: 0.9\nvalues: reward\nstates: a b c\nactions: x y\nobservations: o1 o2\n";

fn parse(src: &str) -> Result<Pomdp, Error> {
    read_pomdp_str(src, Some("test.pomdp"), &ParseOptions::default())
}

fn full(body: &str) -> String {
    format!("{PREAMBLE}{body}")
}

/// A valid model body: identity T, uniform O, rewards by entry.
const VALID: &str = "T: * identity\nO: * uniform\nR: x : a : * : * 1\n";

#[test]
fn all_three_forms_of_t_o_r_agree() {
    let entries = full(
        "T: x : a : a 0.5\nT: x : a : b 0.5\nT: x : b : b 1\nT: x : c : c 1\nT: y identity\n\
         O: * : * : o1 0.25\nO: * : * : o2 0.75\nR: x : a : * : * 2\n",
    );
    let rows = full(
        "T: x : a\n0.5 0.5 0\nT: x : b\n0 1 0\nT: x : c\n0 0 1\nT: y\n1 0 0\n0 1 0\n0 0 1\n\
         O: x\n0.25 0.75\n0.25 0.75\n0.25 0.75\nO: y : *\n0.25 0.75\nR: x : a : *\n2 2\n",
    );
    let a = parse(&entries).unwrap();
    let b = parse(&rows).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.transition_row(0, 0).get(1), 0.5);
    assert_eq!(a.reward(0, 0), 2.0);
}

#[test]
fn later_entries_override_earlier_ones() {
    let m = parse(&full("T: * uniform\nT: x : a : * 0\nT: x : a : c 1\nO: * uniform\nO: x : b : o1 1\nO: x : b : o2 0\nR: * : * : * : * 5\nR: y : * : * : * 7\n")).unwrap();
    assert_eq!(m.transition_row(0, 0).get(2), 1.0);
    assert_eq!(m.transition_row(0, 0).len(), 1);
    assert!((m.transition_row(1, 1).get(0) - 1.0 / 3.0).abs() < 1e-15);
    assert_eq!(m.observation_row(0, 1).get(0), 1.0);
    assert_eq!(m.observation_row(0, 1).get(1), 0.0);
    assert_eq!(m.reward(0, 2), 5.0);
    assert_eq!(m.reward(1, 2), 7.0);
}

#[test]
fn rewards_depending_on_next_state_and_observation_are_averaged() {
    // From a, action x goes to a or b with 0.5 each; observation o1 has 0.25 everywhere.
    let m = parse(&full(
        "T: x : a\n0.5 0.5 0\nT: x : b\n0 1 0\nT: x : c\n0 0 1\nT: y identity\nO: * : * : o1 0.25\nO: * : * : o2 0.75\n\
         R: x : a : a : * 4\nR: x : a : b : o1 8\nR: x : a : b : o2 0\n",
    ))
    .unwrap();
    // 0.5 * 4 + 0.5 * (0.25 * 8 + 0.75 * 0) = 3
    assert!((m.reward(0, 0) - 3.0).abs() < 1e-12);
    // R matrix form: a row per next state, a column per observation.
    let m = parse(&full("T: * identity\nO: * uniform\nR: y : c\n1 2\n3 4\n5 6\n")).unwrap();
    // From c, y stays in c: (5 + 6) / 2
    assert!((m.reward(1, 2) - 5.5).abs() < 1e-12);
    // values: cost negates.
    let m = parse(&format!("{}{}", PREAMBLE.replace("reward", "cost"), VALID)).unwrap();
    assert_eq!(m.reward(0, 0), -1.0);
}

#[test]
fn start_forms() {
    let m = parse(&full(&format!("start: 0.2 0.3 0.5\n{VALID}"))).unwrap();
    assert_eq!(m.initial_belief().prob(2), 0.5);
    let m = parse(&full(&format!("start: b\n{VALID}"))).unwrap();
    assert_eq!(m.initial_belief().prob(1), 1.0);
    let m = parse(&full(&format!("start: uniform\n{VALID}"))).unwrap();
    assert!((m.initial_belief().prob(0) - 1.0 / 3.0).abs() < 1e-15);
    let m = parse(&full(&format!("start include: a c\n{VALID}"))).unwrap();
    assert_eq!(m.initial_belief().prob(1), 0.0);
    assert_eq!(m.initial_belief().prob(2), 0.5);
    let m = parse(&full(&format!("start exclude: a\n{VALID}"))).unwrap();
    assert_eq!(m.initial_belief().prob(0), 0.0);
    assert_eq!(m.initial_belief().prob(1), 0.5);
    let m = parse(&full(VALID)).unwrap();
    assert!((m.initial_belief().prob(1) - 1.0 / 3.0).abs() < 1e-15, "uniform when absent");
}

#[test]
fn counts_indices_comments_and_layout() {
    let src = "# comment\ndiscount:0.5 values:reward states:3 actions:2 observations:2\n\
               T:0 identity T:1:0:2 1 T:1:1:2 1 T:1:2:2 1   # trailing\nO:*:*:0 1\nR:1:2:*:* -3.5e0\n";
    let m = parse(src).unwrap();
    assert_eq!(m.n_states(), 3);
    assert_eq!(m.transition_row(1, 0).get(2), 1.0);
    assert_eq!(m.reward(1, 2), -3.5);
    assert_eq!(m.states().name(2), "2");
}

#[test]
fn reset_rows_take_the_start_belief() {
    let m = parse(&full("start: 0 0.5 0.5\nT: * identity\nT: x : a reset\nO: * uniform\n")).unwrap();
    assert_eq!(m.transition_row(0, 0).get(0), 0.0);
    assert_eq!(m.transition_row(0, 0).get(2), 0.5);
}

/// Each bad input, the line and column of the error, and words the message must contain.
#[test]
fn errors_name_line_column_found_and_expected() {
    let cases: &[(&str, usize, usize, &[&str])] = &[
        ("discount: 1.5\n", 1, 11, &["discount factor", "1.5"]),
        ("discount: 0.9\nvalues: money\n", 2, 9, &["`reward` or `cost`", "`money`"]),
        (
            "discount: 0.9\nvalues: reward\nstates: 3\nactions: 2\nobservations: 2\nT: 2 identity\n",
            6,
            4,
            &["action index below 2"],
        ),
        (&full("T: x : a : q 0.5\n"), 6, 12, &["state", "`q`"]),
        (&full("T: x : a\n0.5 0.5\nO: * uniform\n"), 8, 1, &["3 probabilities", "only 2"]),
        (&full("T: x : a : b 1.5\n"), 6, 14, &["probability", "1.5"]),
        (&full("T: x : a : b 0.5 0.5\n"), 6, 18, &["statement", "more numbers"]),
        (&full("T: * identity\nQ: x\n"), 7, 1, &["statement", "`Q`"]),
        (&full("R: x : a : * : * abc\n"), 6, 18, &["number", "`abc`"]),
        ("states: 3\nactions: 2\n", 3, 1, &["observations:"]),
        (
            &full("T: x : a : b 0.5\nT: x : a : c 0.43\nO: * uniform\n"),
            7,
            1,
            &["T row for action `x`, state `a` sums to 0.93"],
        ),
        (
            &full("T: * identity\nO: x : a : o1 0.3\n"),
            7,
            1,
            &["O row for action `x`, next state `a` sums to 0.3"],
        ),
        (&full("T: * identity\n"), 1, 1, &["O row", "never set"]),
    ];
    for (src, line, column, words) in cases {
        let err = parse(src).expect_err(src);
        let text = err.to_string();
        match &err {
            Error::Parse(p) => {
                assert_eq!((p.location.line, p.location.column), (*line, *column), "{src}\n{text}");
                assert_eq!(p.location.file.as_deref(), Some("test.pomdp"));
            }
            Error::InvalidModel { report } => {
                if *line > 1 {
                    let loc = report.findings[0].location.as_ref().expect("a location");
                    assert_eq!(loc.line, *line, "{text}");
                }
            }
            other => panic!("unexpected error kind {other:?}"),
        }
        for w in *words {
            assert!(text.contains(w), "`{w}` not in: {text}");
        }
        assert!(text.contains("test.pomdp") || !matches!(err, Error::Parse(_)), "{text}");
    }
}

/// What pomdp-solve's and SARSOP's grammar (one and the same) accepts, we accept: signs apart from their
/// numbers, tokens without spaces between them, numbers such as `5.` and `1E+3`.
#[test]
fn what_the_reference_parsers_accept_loads() {
    let m =
        parse(&full("T: * identity\nO: * uniform\nR: x : a : * : * - 5\nR:y:b:*:*-1\nR: x : c : * : * 5.\n"))
            .unwrap();
    assert_eq!((m.reward(0, 0), m.reward(1, 1), m.reward(0, 2)), (-5.0, -1.0, 5.0));
    let m = parse(&full(
        "T: * identity\nO: x\n0.5 0.5\n0.25 0.75\n1E+0 0\nO: y uniform\nR: x : a\n1 2\n3 4\n5 6\n",
    ))
    .unwrap();
    assert_eq!(m.observation_row(0, 2).get(0), 1.0);
    assert_eq!(m.reward(0, 0), 1.5);
    let m = parse("discount: + 0.9\nvalues: reward\nstates: a-b c_d\nactions: 2\nobservations: o-left o-right\nT: * identity\nO: * uniform\n").unwrap();
    assert_eq!(m.discount(), 0.9);
    assert_eq!(m.states().name(0), "a-b");
}

/// Row sums within 1e-5 of 1, which both reference parsers accept, are renormalised with a warning that
/// names the row and its line; the strict reading refuses them, and beyond 1e-5 both refuse.
#[test]
fn row_sums_within_the_reference_tolerance_are_renormalised_with_a_warning() {
    let src =
        full("start: 0.333333 0.333333 0.333331\nT: * identity\nT: x : b\n0.499996 0.5 0\nO: * uniform\n");
    let loaded = load_pomdp_str(&src, Some("test.pomdp"), &ParseOptions::default()).unwrap();
    let row = loaded.model.transition_row(0, 1);
    assert!((row.sum() - 1.0).abs() < 1e-15 && (row.get(1) - 0.5 / 0.999996).abs() < 1e-15);
    assert!((loaded.model.initial_belief().iter().map(|(_, p)| p).sum::<f64>() - 1.0).abs() < 1e-15);
    let text: Vec<String> = loaded.warnings.warnings().map(|w| w.to_string()).collect();
    assert_eq!(text.len(), 2, "{text:?}");
    assert!(text[0].contains("start belief sums to 0.999997: renormalised"), "{text:?}");
    assert!(
        text[1].contains("test.pomdp:8")
            && text[1].contains("T row for action `x`, state `b` sums to 0.999996"),
        "{text:?}"
    );
    let err = read_pomdp_str(&src, Some("test.pomdp"), &ParseOptions::strict()).unwrap_err().to_string();
    assert!(err.contains("sums to 0.999996") && err.contains("within 1e-6"), "{err}");
    // 2e-5 off: refused by both readings, as by pomdp-solve and SARSOP.
    let err = parse(&full("T: * identity\nT: x : b\n0.49998 0.5 0\nO: * uniform\n")).unwrap_err().to_string();
    assert!(err.contains("sums to 0.99998"), "{err}");
    let bad = ParseOptions { renormalise_within: 1e-7, ..ParseOptions::default() };
    let err = read_pomdp_str(&src, None, &bad).unwrap_err().to_string();
    assert!(err.contains("renormalise_within"), "{err}");
}

/// What the reference parsers refuse, we refuse, with the line, the column and what to write instead.
#[test]
fn what_the_reference_parsers_refuse_is_refused_with_a_hint() {
    let cases: &[(&str, usize, usize, &[&str])] = &[
        (
            "values: reward\nstates: 2\nactions: 1\nobservations: 1\nT: * identity\nO: * uniform\n",
            5,
            1,
            &["`discount:`", "require"],
        ),
        (
            "discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: * identity\nO: * uniform\n",
            5,
            1,
            &["`values:`", "values: reward"],
        ),
        (&full("T: x : a : b .5\n"), 6, 14, &["`.5`", "write `0.5`"]),
        (&full("T: x : a : b +0.5\n"), 6, 14, &["probability", "no sign"]),
        (&full("T: x : -1 : b 0.5\n"), 6, 8, &["state", "no sign"]),
        (&full("start: 1\nT: * identity\n"), 7, 1, &["3 probabilities", "start include: 1"]),
        (&full("start include: *\n"), 6, 16, &["`*`", "start: uniform"]),
        (&full("T: * identity\nstart: uniform\n"), 7, 1, &["`start` comes right after the preamble"]),
        (&full("T: * identity\ndiscount: 0.5\n"), 7, 1, &["preamble", "move this line above"]),
        (&full("start: uniform\nvalues: cost\n"), 7, 1, &["preamble", "above `start`"]),
        (&full("T: * identity\nO: x identity\n"), 7, 6, &["`identity` is for T matrices only"]),
        ("discount: 0.9\nvalues: reward\nstates: a reset b\n", 3, 11, &["`reset` is a keyword"]),
        ("discount: 0.9\nvalues: reward\nstates: uniform\n", 3, 9, &["`uniform` is a keyword"]),
        ("discount: 0.9\nvalues: reward\x0c\n", 2, 15, &["character", "outside `#` comments"]),
        (&full("T: x : a : b 0.5x\n"), 6, 14, &["malformed number `0.5x`", "space"]),
        (&full("R: x : a : * : * 1e999\n"), 6, 18, &["1e999", "too large"]),
        (&full("T: x : a : b 1.2.3\n"), 6, 14, &["malformed number `1.2.3`", "put a space"]),
        ("discount: 0.9\nvalues: reward\nstates:\nactions: 2\n", 4, 1, &["`states:` is empty"]),
    ];
    for (src, line, column, words) in cases {
        let err = parse(src).expect_err(src);
        let text = err.to_string();
        let Error::Parse(p) = &err else { panic!("{src}: {err:?}") };
        assert_eq!((p.location.line, p.location.column), (*line, *column), "{src}\n{text}");
        for w in *words {
            assert!(text.contains(w), "`{w}` not in: {text}");
        }
    }
}

/// A model whose names are keywords of the format writes them as indices, so that it reads back.
#[test]
fn names_that_are_keywords_are_written_as_indices() {
    let mut b = PomdpBuilder::new(
        Space::named(["start", "reset"]).unwrap(),
        Space::named(["T"]).unwrap(),
        Space::named(["identity"]).unwrap(),
    );
    for s in 0..2 {
        b.transition(0, s, s, 1.0).observation(0, s, 0, 1.0);
    }
    let m = b.build().unwrap();
    let back = parse(&m.to_pomdp_string()).unwrap();
    assert_eq!(back.n_states(), 2);
    assert_eq!(back.transition_row(0, 1).get(1), 1.0);
}

#[test]
fn limits_stop_huge_declarations_without_allocating() {
    let err = parse("discount: 0.9\nvalues: reward\nstates: 99999999999\n").unwrap_err();
    assert!(err.to_string().contains("between 1 and"), "{err}");
    let opts = ParseOptions { max_entries: 1000, ..ParseOptions::small() };
    let src = "discount: 0.9\nvalues: reward\nstates: 100\nactions: 1\nobservations: 1\nT: * uniform\nO: * uniform\n";
    let err = read_pomdp_str(src, None, &opts).unwrap_err();
    assert!(err.to_string().contains("max_entries"), "{err}");
}

fn arb_model() -> impl Strategy<Value = Pomdp> {
    (1usize..6, 1usize..4, 1usize..4, any::<bool>(), 0.01f64..0.99).prop_flat_map(
        |(ns, na, no, named, gamma)| {
            let row = |n: usize| proptest::collection::vec(prop_oneof![Just(0.0), 0.001f64..1.0], n);
            (
                proptest::collection::vec(row(ns), ns * na),
                proptest::collection::vec(row(no), ns * na),
                proptest::collection::vec(-100.0f64..100.0, ns * na),
                row(ns),
                Just((ns, na, no, named, gamma)),
            )
                .prop_map(|(t, o, r, start, (ns, na, no, named, gamma))| {
                    let space = |n: usize, p: &str| {
                        if named {
                            Space::named((0..n).map(|i| format!("{p}{i}"))).unwrap()
                        } else {
                            Space::indexed(n)
                        }
                    };
                    let mut b = PomdpBuilder::new(space(ns, "s"), space(na, "a"), space(no, "o"));
                    b.discount(gamma);
                    let normalised = |w: &[f64]| {
                        let total: f64 = w.iter().sum();
                        if total == 0.0 {
                            (0..w.len()).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect::<Vec<_>>()
                        } else {
                            w.iter().map(|x| x / total).collect()
                        }
                    };
                    for a in 0..na {
                        for s in 0..ns {
                            for (k, p) in normalised(&t[a * ns + s]).into_iter().enumerate() {
                                b.transition(a, s, k, p);
                            }
                            for (k, p) in normalised(&o[a * ns + s]).into_iter().enumerate() {
                                b.observation(a, s, k, p);
                            }
                            b.reward(a, s, r[a * ns + s]);
                        }
                    }
                    b.initial(Belief::from_dense(&normalised(&start)).unwrap());
                    b.build().unwrap()
                })
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn written_models_read_back_equal(model in arb_model()) {
        let text = model.to_pomdp_string();
        let back: Pomdp = text.parse().unwrap();
        prop_assert_eq!(back, model);
    }

    #[test]
    fn arbitrary_text_never_panics(src in "\\PC{0,200}") {
        let _ = read_pomdp_str(&src, None, &ParseOptions::small());
    }

    #[test]
    fn mutated_valid_files_never_panic(cut in 0usize..400, insert in "[ :*#0-9a-zTOR.\\n-]{0,12}") {
        let base = full("start: 0.2 0.3 0.5\nT: * identity\nT: x : a\n0.5 0.5 0\nO: * uniform\nR: x : a : * : * 1\nR: y : b\n1 2\n3 4\n5 6\n");
        let at = cut.min(base.len());
        let src = format!("{}{}{}", &base[..at], insert, &base[at..]);
        let _ = read_pomdp_str(&src, None, &ParseOptions::small());
    }
}
