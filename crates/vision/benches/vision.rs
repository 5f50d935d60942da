//! Speed of the vision steps: labelling a 640x480 frame with the look-up table (target: under 2 ms), building
//! the table, EM on 17k pixels (VISION.md: scikit-learn's GaussianMixture k=3 takes 0.2-0.7 s there), the
//! pyramids, Lucas-Kanade and corners on a 640x480 pair, ORB on graf1 and Hamming matching.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use hri_vision::experiments::illumination::ALL_LABELS;
use hri_vision::orb::{Orb, OrbParams, match_descriptors};
use hri_vision::*;

fn bench(c: &mut Criterion) {
    let dir = hri_data::test_file("vision-data/mls-colorchecker-illum");
    let data = MlsDataset::read(&dir).unwrap();
    let tile = data.tile("2HAL_DESK").unwrap();
    let samples = tile.samples(&ALL_LABELS, Columns::Even);
    let models =
        LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Fixed(ModelKind::Gmm { k: 1 }))
            .unwrap();
    let lut = LookupTable::build(&models, 7).unwrap();
    // A 640x480 frame made of the tile's pixels.
    let frame: Vec<u8> =
        (0..640 * 480).flat_map(|i| tile.frame.pixels[i % tile.frame.pixels.len()]).collect();
    let mut out = Vec::with_capacity(640 * 480);
    c.bench_function("lut_label_640x480", |b| {
        b.iter(|| lut.label_into(std::hint::black_box(&frame), &mut out))
    });
    c.bench_function("models_label_640x480", |b| {
        b.iter(|| {
            frame.chunks_exact(3).map(|p| models.classify([p[0], p[1], p[2]]).0 as usize).sum::<usize>()
        })
    });
    let mut g = c.benchmark_group("slow");
    g.sample_size(10);
    g.bench_function("lut_build_7bit_20_labels", |b| b.iter(|| LookupTable::build(&models, 7).unwrap()));
    let pts: Vec<[f64; 3]> =
        tile.frame.pixels.iter().take(17_000).map(|p| ColourSpace::Rgb.convert(*p)).collect();
    g.bench_function("gmm_k3_17k_pixels", |b| {
        b.iter(|| Gmm::fit(&pts, &GmmParams { k: 3, ..GmmParams::default() }).unwrap())
    });
    g.finish();
    // Motion: a 640x480 pair (OpenCV's basketball frames, as the reference script decoded them when present).
    let shared = hri_data::test_file("vision-data/opencv-samples");
    let a = Grey::read(&shared.join("basketball1.png")).unwrap();
    let b = Grey::read(&shared.join("basketball2.png")).unwrap();
    let params = LkParams { fb_max_error: None, ..LkParams::default() };
    let corners = good_features(&a, &CornerParams::default());
    let (pa, pb) = (Pyramid::new(&a, &params), Pyramid::new(&b, &params));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    c.bench_function("pyramid_640x480", |bch| bch.iter(|| Pyramid::new(&a, &params)));
    c.bench_function("lk_300_points_prebuilt_pyramids_1_thread", |bch| {
        bch.iter(|| one.install(|| track_pyramids(&pa, &pb, &corners, &params)))
    });
    c.bench_function("lk_300_points_with_pyramids_1_thread", |bch| {
        bch.iter(|| {
            one.install(|| {
                let (pa, pb) = (Pyramid::new(&a, &params), Pyramid::new(&b, &params));
                track_pyramids(&pa, &pb, &corners, &params)
            })
        })
    });
    c.bench_function("good_features_640x480", |bch| bch.iter(|| good_features(&a, &CornerParams::default())));
    // ORB (500 keypoints, 8 levels) on graf1, 800x640, 8-bit samples as OpenCV is given them.
    let graf = Grey::read(&shared.join("graf1.png")).unwrap();
    let bytes: Vec<u8> = graf.data.iter().map(|v| *v as u8).collect();
    let orb = OrbParams::default();
    c.bench_function("orb_500_graf1_800x640", |bch| {
        bch.iter(|| Orb::detect_bytes(graf.width, graf.height, &bytes, &orb).unwrap())
    });
    let (d1, d3) = (
        Orb::detect(&graf, &orb).unwrap().descriptors,
        Orb::detect(&Grey::read(&shared.join("graf3.png")).unwrap(), &orb).unwrap().descriptors,
    );
    c.bench_function("match_500x500_cross_check_1_thread", |bch| {
        bch.iter(|| one.install(|| match_descriptors(&d1, &d3, true)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
