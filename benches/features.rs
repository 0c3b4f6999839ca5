//! Parsing and framing of CMM features: 100,000 features (16,666 poses of 6 features, and
//! the base) as DMIS and as a features CSV, parsed and turned into frames; and QIF results
//! files of about 33 and 100 MB read from disk as a stream, to show time linear in size.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use hexcal::cmm::assemble::{LabelMap, assemble};
use hexcal::cmm::probing::ProbeSetup;
use hexcal::io::features::{features_to_csv, parse_dmis, parse_features_csv, parse_label_map};
use hexcal::measurement::PoseId;
use hexcal::sim::features::{SITE_LABEL_MAP, probe, to_dmis, to_qif};
use hexcal::sim::{SimOptions, Simulator};

fn bench(c: &mut Criterion) {
    let robot = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))
        .expect("robot")
        .robot;
    let mut sim = Simulator::new(&robot, SimOptions::default().noise_free(), 1).expect("sim");
    let targets = sim.sample_targets(16_666).expect("targets");
    let data: Vec<_> = sim
        .measure(&targets, 1)
        .expect("measure")
        .into_iter()
        .map(|(m, _)| m)
        .collect();
    let features = probe(&data, &ProbeSetup::default());
    let ids: Vec<PoseId> = data.iter().map(|m| m.id.clone()).collect();
    let dmis = to_dmis(&features, true);
    let csv = features_to_csv(&features);
    let site = parse_label_map(SITE_LABEL_MAP, Path::new("labels.toml")).expect("map");
    eprintln!(
        "features bench: {} features, DMIS {:.1} MB, CSV {:.1} MB",
        features.len(),
        dmis.len() as f64 / 1e6,
        csv.len() as f64 / 1e6
    );
    let mut g = c.benchmark_group("features_100k");
    g.sample_size(10);
    g.bench_function("parse_dmis_inch", |b| {
        b.iter(|| parse_dmis(&dmis, Path::new("f.dmo")).expect("parses"))
    });
    g.bench_function("parse_csv", |b| {
        b.iter(|| parse_features_csv(&csv, Path::new("f.csv")).expect("parses"))
    });
    let parsed = parse_dmis(&dmis, Path::new("f.dmo"))
        .expect("parses")
        .features;
    g.bench_function("frames_from_dmis_features", |b| {
        b.iter(|| assemble(&parsed, &site, &ids).expect("frames"))
    });
    g.bench_function("parse_and_frame_dmis", |b| {
        b.iter(|| {
            let f = parse_dmis(&dmis, Path::new("f.dmo")).expect("parses");
            assemble(&f.features, &site, &ids).expect("frames")
        })
    });
    let csv_features = parse_features_csv(&csv, Path::new("f.csv"))
        .expect("parses")
        .features;
    g.bench_function("frames_from_csv_features", |b| {
        b.iter(|| assemble(&csv_features, &LabelMap::default(), &ids).expect("frames"))
    });
    g.finish();

    // QIF in inches from disk: the 100,000 features above, and three times as many.
    let more_targets = sim.sample_targets(50_000).expect("targets");
    let more: Vec<_> = sim
        .measure(&more_targets, 20_000)
        .expect("measure")
        .into_iter()
        .map(|(m, _)| m)
        .collect();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut g = c.benchmark_group("qif_read");
    g.sample_size(10);
    for (name, set) in [("100k_features", &data), ("300k_features", &more)] {
        let features = probe(set, &ProbeSetup::default());
        let path = dir.path().join(format!("{name}.qif"));
        std::fs::write(&path, to_qif(&features, true)).expect("write");
        let mb = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
        eprintln!("qif bench: {name}: {} features, {mb:.1} MB", features.len());
        g.bench_function(name, |b| {
            b.iter(|| hexcal::io::features::read_features(&path).expect("reads"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
