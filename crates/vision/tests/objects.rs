//! Layered object models on a small caltech101-10 subset (the full T1 is `hri vision eval t1`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_vision::experiments::recognition::T1;
use hri_vision::objects::ObjectParams;

#[test]
fn a_small_subset_is_learned_and_recognised_well_above_chance() {
    let data = hri_data::test_file("vision-data/caltech101-10");
    let all = hri_vision::objects::read_labels(&data).unwrap();
    // Three classes, 10 training and 5 evaluation images each, written as a labels.csv of absolute paths.
    let mut csv = String::from("path,label,split\n");
    for class in ["Motorbikes", "stop_sign", "soccer_ball"] {
        for split in ["train", "val"] {
            let take = if split == "train" { 10 } else { 5 };
            for img in all.iter().filter(|i| i.label == class && i.split == split).take(take) {
                csv.push_str(&format!("{},{},{}\n", img.path.display(), img.label, img.split));
            }
        }
    }
    let dir = std::env::temp_dir().join(format!("hri-vision-t1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("labels.csv"), csv).unwrap();
    let mut t1 = T1::standard(&hri_data::root());
    t1.data = dir.clone();
    t1.params = ObjectParams {
        words: 40,
        segment_words: 8,
        samples_per_image: 60,
        long_side: 120,
        ..ObjectParams::default()
    };
    t1.bootstrap_labels = 3;
    t1.bootstrap_rounds = 1;
    let (summary, out) = t1.run(&|_| {}).unwrap();
    assert_eq!(summary.images, (30, 15));
    assert!(summary.accuracy > 0.6, "{summary:?}");
    assert_eq!(summary.components.len(), hri_vision::objects::COMPONENTS.len());
    assert_eq!(summary.confusion.iter().flatten().sum::<usize>(), 15);
    assert_eq!(summary.bootstrap.len(), 2);
    // Every class has at least one sub-category model, and the one-model ablation is measured.
    assert_eq!(summary.subcategories.len(), 3);
    assert!(summary.subcategories.iter().all(|(_, n, sizes)| *n >= 1 && sizes.len() == *n));
    assert!((0.0..=1.0).contains(&summary.one_model_per_class));
    assert!(!out.series("merged").is_empty());
    // A split that does not exist is an error that says so.
    t1.eval_splits = vec!["nope".into()];
    assert!(t1.run(&|_| {}).unwrap_err().to_string().contains("split"));
}
