//! Policy files: SARSOP XML and JSON, both ways.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_pomdp::format::{policy_from_json, policy_to_json, read_policy_xml};
use hri_pomdp::{AlphaVector, AlphaVectorPolicy, Error};
use proptest::prelude::*;

#[test]
fn reads_sarsop_xml_and_sparse_vectors() {
    let xml = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<Policy version="0.1" type="value" model="t.pomdp">
<AlphaVector vectorLength="3" numObsValue="1" numVectors="2">
<Vector action="1" obsValue="0">1.5 -2 3e-1 </Vector>
<SparseVector action="0" obsValue="0"><Entry>2 4.5</Entry></SparseVector>
</AlphaVector>
</Policy>"#;
    let p = read_policy_xml(xml, Some("p.policy")).unwrap();
    assert_eq!(p.len(), 2);
    assert_eq!(p.vectors()[0].values, vec![1.5, -2.0, 0.3]);
    assert_eq!(p.vectors()[1].values, vec![0.0, 0.0, 4.5]);
    assert_eq!(p.model.as_deref(), Some("t.pomdp"));
}

#[test]
fn xml_errors_have_positions() {
    let bad = "<Policy>\n<AlphaVector vectorLength=\"2\" numVectors=\"1\">\n<Vector action=\"0\">1 x</Vector>\n</AlphaVector></Policy>";
    let err = read_policy_xml(bad, Some("p.policy")).unwrap_err();
    match &err {
        Error::Parse(p) => assert_eq!(p.location.line, 3, "{err}"),
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("`x`"), "{err}");
    let short = "<Policy><AlphaVector vectorLength=\"3\" numVectors=\"1\"><Vector action=\"0\">1 2</Vector></AlphaVector></Policy>";
    assert!(read_policy_xml(short, None).unwrap_err().to_string().contains("3 values"));
    let count = "<Policy><AlphaVector vectorLength=\"1\" numVectors=\"2\"><Vector action=\"0\">1</Vector></AlphaVector></Policy>";
    assert!(read_policy_xml(count, None).unwrap_err().to_string().contains("numVectors"));
    assert!(read_policy_xml("not xml at all", None).is_err());
}

fn arb_policy() -> impl Strategy<Value = AlphaVectorPolicy> {
    (1usize..6, 1usize..4).prop_flat_map(|(ns, na)| {
        proptest::collection::vec((0..na, proptest::collection::vec(-1e6f64..1e6, ns)), 1..6).prop_map(
            move |vs| {
                let vectors = vs.into_iter().map(|(action, values)| AlphaVector { action, values }).collect();
                AlphaVectorPolicy::new(ns, na, vectors).unwrap()
            },
        )
    })
}

proptest! {
    #[test]
    fn xml_round_trip(p in arb_policy()) {
        let back = read_policy_xml(&p.to_xml_string(), None).unwrap().with_n_actions(p.n_actions()).unwrap();
        prop_assert_eq!(back, p);
    }

    #[test]
    fn json_round_trip(p in arb_policy()) {
        let back = policy_from_json(&policy_to_json(&p)).unwrap();
        prop_assert_eq!(back, p);
    }

    #[test]
    fn arbitrary_xml_never_panics(src in "[<>/=\" a-zA-Z0-9.\\n-]{0,200}") {
        let _ = read_policy_xml(&src, None);
    }
}
