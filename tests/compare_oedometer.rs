//! `compare` of an oedometer run with a native Rockable run, on the shipped 20-tube case
//! (data/rockable/oedometer-20: native snapshots conf0..conf12, to strain 0.09; our full run to 0.5).

mod common;

use shellcrush::io::Table;
use shellcrush::rockable::compare_oedometer::{CSV_COLUMNS, compare_oedometer, is_oedometer_run};
use std::path::{Path, PathBuf};

fn fixture(part: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/rockable/oedometer-20")
        .join(part)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shellcrush-compare-oedometer-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of the fixture's `part` (native or ours) in `dir`, without the files of `skip`.
fn copy(part: &str, dir: &Path, skip: &[&str]) -> PathBuf {
    let to = dir.join(part);
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(fixture(part)).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !skip.contains(&name.as_str()) {
            std::fs::copy(e.path(), to.join(&name)).unwrap();
        }
    }
    to
}

fn finite(v: &serde_json::Value, key: &str) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("compare.json: {key} missing or not a number: {}", v[key]));
    assert!(x.is_finite(), "compare.json: {key} = {x}");
    x
}

#[test]
fn fixture_runs_agree_until_breakage() {
    let dir = scratch("fixture");
    let out = dir.join("compare");
    assert!(is_oedometer_run(&fixture("ours")));
    assert!(!is_oedometer_run(&fixture("native")));
    let c = compare_oedometer(&fixture("ours"), &fixture("native"), &out).unwrap();

    // The same sample and cell on both sides.
    assert_eq!((c.n_tubes, c.interfaces), (20, 240));
    assert!((c.cell_radius_theirs_m - 0.04).abs() < 1e-12, "{c:?}");
    assert!((c.initial_height_theirs_m - c.initial_height_ours_m).abs() < 1e-12);
    assert!(c.strain_from < 1e-3 && c.strain_to > 0.49, "{c:?}");

    // Stress at strain 0.02: the elastic rise before any break, within 5 %.
    let at = c
        .stress_at
        .iter()
        .find(|s| s.strain == 0.02)
        .expect("stress at strain 0.02");
    eprintln!(
        "stress at 0.02: ours {:.4e} Pa, native {:.4e} Pa",
        at.stress_top_ours_pa, at.stress_top_theirs_pa
    );
    assert!(at.stress_top_theirs_pa > 1e4, "{at:?}");
    assert!(at.relative_difference.abs() < 0.05, "{at:?}");
    // Until the first break the curves agree closely (the noise of the loose start aside).
    let early = c.stress_log10_rms_to_first_break.unwrap();
    assert!(early < 0.1, "{c:?}");
    assert!(c.stress_log10_rms.unwrap() >= early);

    // First break: ours lies within the native snapshots that bracket theirs (widened by 0.005), and
    // at the native resolution both are seen at the same snapshot.
    let ours = c.first_break_strain_ours.unwrap();
    let (after, by) = (
        c.first_break_strain_theirs_after.unwrap(),
        c.first_break_strain_theirs.unwrap(),
    );
    eprintln!("first break: ours {ours:.4}, native between {after:.4} and {by:.4}");
    assert!(ours > after - 0.005 && ours < by + 0.005, "{c:?}");
    let ours_snap = c.first_break_strain_ours_at_snapshots.unwrap();
    assert!((ours_snap - by).abs() < 0.005, "{c:?}");
    // 10 % of 240 broken: ours does by strain 0.3, the native snapshots here end at 11.
    assert_eq!(c.broken_interfaces_threshold, 24);
    assert!(
        c.strain_at_10_percent_broken_ours
            .is_some_and(|s| s > 0.1 && s < 0.4)
    );
    assert!(c.strain_at_10_percent_broken_theirs.is_none());

    // Rows: the seven snapshots; the early ones measured by importing them, bit for bit as the
    // count from their Interfaces blocks.
    assert_eq!(c.rows.len(), 7);
    assert!(c.rows.windows(2).all(|w| w[1].strain > w[0].strain));
    assert_eq!(c.rows[0].strain, 0.0);
    assert_eq!(c.snapshot_measure_max_difference, Some(0.0));
    assert!(c.rows[..4].iter().all(|r| r.theirs_measured_by == "import"));
    for r in &c.rows {
        assert!(r.stress_top_ours_pa.is_some_and(f64::is_finite), "{r:?}");
        let e = r.void_ratio_ours.unwrap();
        assert!((e - r.void_ratio_theirs).abs() < 1e-6 * e, "{r:?}");
        let es = r.modified_void_ratio_ours.unwrap();
        assert!(
            (es - r.modified_void_ratio_theirs).abs() < 1e-6 * es,
            "{r:?}"
        );
        assert_eq!(
            r.breakage_ratio_ours,
            Some(r.breakage_ratio_theirs),
            "{r:?}"
        );
        let diff = r.broken_interfaces_ours.unwrap() as i64 - r.broken_interfaces_theirs as i64;
        assert!(diff.abs() <= 1, "{r:?}");
    }
    // conf0 is the start, before the first plate record.
    assert!(c.rows[0].stress_top_theirs_pa.is_none());
    assert!(c.rows[1..].iter().all(|r| r.stress_top_theirs_pa.is_some()));

    // compare.json: every scalar present and finite, nulls where the native snapshots end.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    for key in [
        "n_tubes",
        "interfaces",
        "cell_radius_theirs_m",
        "initial_height_ours_m",
        "initial_height_theirs_m",
        "strain_from",
        "strain_to",
        "stress_log10_rms",
        "stress_log10_rms_points",
        "stress_log10_rms_to_first_break",
        "first_break_strain_ours",
        "first_break_strain_ours_at_snapshots",
        "first_break_strain_theirs",
        "first_break_strain_theirs_after",
        "broken_interfaces_threshold",
        "strain_at_10_percent_broken_ours",
        "snapshot_measure_max_difference",
    ] {
        finite(&json, key);
    }
    assert!(json["strain_at_10_percent_broken_theirs"].is_null());
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for r in rows {
        for key in [
            "strain",
            "time_theirs_s",
            "stress_top_ours_pa",
            "stress_bottom_ours_pa",
            "broken_interfaces_ours",
            "broken_interfaces_theirs",
            "breakage_ratio_ours",
            "breakage_ratio_theirs",
            "void_ratio_ours",
            "void_ratio_theirs",
            "modified_void_ratio_ours",
            "modified_void_ratio_theirs",
        ] {
            finite(r, key);
        }
    }
    for key in ["strain", "stress_top_ours_pa", "stress_top_theirs_pa"] {
        for s in json["stress_at"].as_array().unwrap() {
            finite(s, key);
        }
    }

    // compare.csv: one row per snapshot, the documented columns.
    let csv = Table::read(&out.join("compare.csv")).unwrap();
    for col in CSV_COLUMNS {
        assert_eq!(csv.column(col).unwrap().len(), 7, "{col}");
    }
    assert_eq!(
        csv.column("broken_interfaces_theirs").unwrap(),
        c.rows
            .iter()
            .map(|r| r.broken_interfaces_theirs as f64)
            .collect::<Vec<_>>()
    );

    // Figures: stress (compare) and broken interfaces (compare_broken), PNG and SVG, with both curves.
    for stem in ["compare", "compare_broken"] {
        let png = out.join(format!("{stem}.png"));
        common::assert_png(&png, (900, 600));
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{stem}.png"
        );
        let svg_path = out.join(format!("{stem}.svg"));
        common::assert_svg(&svg_path, (900, 600));
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        assert!(
            svg.contains("Rockable") && svg.contains("shellcrush"),
            "{stem}.svg"
        );
        assert!(svg.len() > 20_000, "{stem}.svg: {} bytes", svg.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_native_runs_name_the_file() {
    let dir = scratch("bad");
    let ours = fixture("ours");
    let run = |native: &Path| compare_oedometer(&ours, native, &dir.join("out")).unwrap_err();
    let one_line = |e: &str, needles: &[&str]| {
        eprintln!("{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        for n in needles {
            assert!(e.contains(n), "'{e}' does not mention '{n}'");
        }
    };

    // A missing plate file.
    let native = copy("native", &dir.join("no-plate"), &["plate_bottom.txt"]);
    one_line(&run(&native), &["plate_bottom.txt"]);

    // A truncated snapshot: the count of its last block is not met; the error names file and line.
    let native = copy("native", &dir.join("truncated"), &[]);
    let conf = native.join("conf4");
    let text = std::fs::read_to_string(&conf).unwrap();
    std::fs::write(&conf, &text[..text.len() / 2]).unwrap();
    let e = run(&native);
    one_line(&e, &["conf4:"]);
    assert!(
        e.split("conf4:").nth(1).is_some_and(|rest| rest
            .split(':')
            .next()
            .unwrap()
            .parse::<usize>()
            .is_ok()),
        "no line number: {e}"
    );

    // A corrupt plate record: file and line.
    let native = copy("native", &dir.join("corrupt"), &[]);
    let top = native.join("plate_top.txt");
    let mut lines: Vec<String> = std::fs::read_to_string(&top)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    lines[9] = lines[9].replacen(' ', " x", 1);
    std::fs::write(&top, lines.join("\n")).unwrap();
    one_line(&run(&native), &["plate_top.txt:10:"]);

    // No input.txt, no dataExtractors.txt.
    let native = copy("native", &dir.join("no-input"), &["input.txt"]);
    one_line(&run(&native), &["input.txt"]);
    let native = copy(
        "native",
        &dir.join("no-extractors"),
        &["dataExtractors.txt"],
    );
    one_line(&run(&native), &["dataExtractors.txt"]);

    // Our side: no summary.json, or not an oedometer run at all.
    let bad_ours = copy("ours", &dir.join("ours-no-summary"), &["summary.json"]);
    let e = compare_oedometer(&bad_ours, &fixture("native"), &dir.join("out")).unwrap_err();
    one_line(&e, &["summary.json"]);
    assert!(!is_oedometer_run(&bad_ours));
    let e =
        compare_oedometer(&fixture("native"), &fixture("native"), &dir.join("out")).unwrap_err();
    one_line(&e, &["oedometer.csv"]);
    assert!(!dir.join("out").exists(), "nothing is written on an error");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The round trip in CI: our oedometer run of the shipped sample with the native run's laws (today's
/// binary, to strain 0.06) against the shipped native files, through the CLI. It also writes the rows
/// of the shipped run of ours (an older binary) bit for bit.
#[test]
fn a_fresh_run_of_ours_compares_with_the_native_run() {
    let dir = scratch("fresh");
    let cfg = dir.join("oedometer.toml");
    std::fs::write(
        &cfg,
        format!(
            "include = \"{}\"\n[oedometer]\nphases = [{{ action = \"load\", until_strain = 0.06 }}]\n",
            fixture("ours/oedometer.toml").display()
        ),
    )
    .unwrap();
    let run = dir.join("run");
    let out = common::bin()
        .arg("--quiet")
        .arg("oedometer")
        .arg(&cfg)
        .arg("--sample")
        .arg(fixture("sample.json"))
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    common::assert_success(&out);
    let rows = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    let (fresh, shipped) = (
        rows(&run.join("oedometer.csv")),
        rows(&fixture("ours/oedometer.csv")),
    );
    assert!(fresh.len() > 400);
    // Every column of the shipped file (written before the CSV gained inertial_number_paper), by name.
    let header =
        |rows: &[String]| -> Vec<String> { rows[0].split(',').map(String::from).collect() };
    let (fresh_header, shipped_header) = (header(&fresh), header(&shipped));
    let picked: Vec<usize> = shipped_header
        .iter()
        .map(|name| {
            fresh_header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("the fresh run has no column {name}"))
        })
        .collect();
    let shared = |row: &str| -> String {
        let values: Vec<&str> = row.split(',').collect();
        picked
            .iter()
            .map(|&k| values[k])
            .collect::<Vec<_>>()
            .join(",")
    };
    let fresh_shared: Vec<String> = fresh.iter().map(|r| shared(r)).collect();
    assert_eq!(
        fresh_shared[..],
        shipped[..fresh.len()],
        "the shipped rows, bit for bit"
    );
    // Both definitions of b from the run's last checkpoint: the break times give the CSV's b at every
    // row, the markers of the first definition are the summary's, and a ring of sectors is opened no
    // later than it is fragmented.
    let out = common::bin()
        .arg("breakage")
        .arg(&run)
        .arg("--sample")
        .arg(fixture("sample.json"))
        .output()
        .unwrap();
    common::assert_success(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("equals the CSV's at all"));
    let read_json = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (markers, summary) = (
        read_json(&run.join("breakage_definitions.json")),
        read_json(&run.join("summary.json")),
    );
    assert_eq!(markers["fragmented"]["slope"], summary["breakage_slope"]);
    assert!(summary["breakage_slope"][0].as_f64().unwrap() > 0.0);
    let tubes = std::fs::read_to_string(run.join("tube_breaks.csv")).unwrap();
    let mut fragmented = 0;
    for line in tubes.lines().skip(1) {
        let at: Vec<Option<f64>> = line.split(',').skip(1).map(|x| x.parse().ok()).collect();
        if let Some(f) = at[0] {
            fragmented += 1;
            assert!(at[1].is_some_and(|o| o <= f), "tube {line}");
        }
    }
    assert!(fragmented >= 2, "{tubes}");
    // The run's own column of the second definition is the one recomputed from the break times.
    let column = |file: &str, name: &str| {
        shellcrush::io::Table::read(&run.join(file))
            .unwrap()
            .column(name)
            .unwrap()
    };
    for name in ["breakage_ratio_opened", "modified_void_ratio_opened"] {
        let (written, recomputed) = (
            column("oedometer.csv", name),
            column("breakage_definitions.csv", name),
        );
        assert_eq!(written.len(), recomputed.len());
        for (w, r) in written.iter().zip(&recomputed) {
            assert!(
                (w - r).abs() <= 1e-12 * w.abs().max(1.0),
                "{name}: {w} vs {r}"
            );
        }
    }
    let out = common::bin()
        .arg("compare")
        .arg(&run)
        .arg(fixture("native"))
        .output()
        .unwrap();
    common::assert_success(&out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("compare/compare.json")).unwrap())
            .unwrap();
    let at = |strain: f64, side: &str| {
        json["stress_at"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| (r["strain"].as_f64().unwrap() - strain).abs() < 1e-12)
            .and_then(|r| r[side].as_f64())
            .unwrap_or_else(|| panic!("no stress at {strain} for {side}: {json}"))
    };
    let (ours, theirs) = (
        at(0.02, "stress_top_ours_pa"),
        at(0.02, "stress_top_theirs_pa"),
    );
    assert!(
        (ours / theirs - 1.0).abs() < 0.05,
        "{ours} vs {theirs} Pa at strain 0.02"
    );
    // The native first break is known to its snapshots (0.015 of strain apart): ours lies within.
    let first = finite(&json, "first_break_strain_ours");
    let (after, by) = (
        finite(&json, "first_break_strain_theirs_after"),
        finite(&json, "first_break_strain_theirs"),
    );
    assert!(
        after - 0.005 <= first && first <= by + 0.005,
        "{first} not in [{after}, {by}]"
    );
    for f in ["compare.png", "compare.svg", "compare_broken.png"] {
        assert!(
            std::fs::metadata(run.join("compare").join(f))
                .unwrap()
                .len()
                > 1000,
            "{f}"
        );
    }
}
