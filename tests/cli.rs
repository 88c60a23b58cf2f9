//! The `dual-arm-guard` command line: its JSON keys are a contract other tools read.

mod common;

use common::scenario_a;
use std::io::Write;
use std::process::{Command, Stdio};

fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dual-arm-guard"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn line(q1: &[f64; 6], q2: &[f64; 6], sep: &str) -> String {
    q1.iter()
        .chain(q2)
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(sep)
}

#[test]
fn distance_reads_lines_and_writes_one_json_object_each() {
    let (a1, a2) = scenario_a(0.0);
    let (b1, b2) = scenario_a(1.2);
    let input = format!(
        "# a trajectory\n{}\n\n{}  # contact\n",
        line(&a1, &a2, ","),
        line(&b1, &b2, " ")
    );
    let (code, out, err) = run(&["distance"], &input);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        for key in ["d", "p1", "p2", "link1", "link2", "gjk_calls", "collision"] {
            assert!(r.get(key).is_some(), "missing {key} in {r}");
        }
        let p1: Vec<f64> = serde_json::from_value(r["p1"].clone()).unwrap();
        let p2: Vec<f64> = serde_json::from_value(r["p2"].clone()).unwrap();
        let gap =
            ((p1[0] - p2[0]).powi(2) + (p1[1] - p2[1]).powi(2) + (p1[2] - p2[2]).powi(2)).sqrt();
        assert!((gap - r["d"].as_f64().unwrap()).abs() < 1e-9 || r["collision"].as_bool().unwrap());
    }
    assert!(rows[0]["d"].as_f64().unwrap() > 0.2);
    assert_eq!(rows[1]["collision"], true);
    assert_eq!(
        (rows[1]["link1"].as_u64(), rows[1]["link2"].as_u64()),
        (Some(2), Some(3))
    );
}

#[test]
fn both_modes_agree_and_all_pairs_calls_gjk_on_every_pair() {
    let (a1, a2) = scenario_a(0.8);
    let (code, out, err) = run(&["distance", "--mode", "both"], &line(&a1, &a2, ","));
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["hierarchical"]["d"], v["all_pairs"]["d"]);
    assert_eq!(v["all_pairs"]["gjk_calls"], 16);
    assert!(v["hierarchical"]["gjk_calls"].as_u64().unwrap() < 16);
}

#[test]
fn base2_moves_arm_two() {
    let (a1, a2) = scenario_a(0.0);
    let (_, near, _) = run(&["distance"], &line(&a1, &a2, ","));
    let (code, far, err) = run(&["distance", "--base2=0,5,0,0.3"], &line(&a1, &a2, ","));
    assert_eq!(code, 0, "{err}");
    let d = |s: &str| {
        serde_json::from_str::<serde_json::Value>(s.trim()).unwrap()["d"]
            .as_f64()
            .unwrap()
    };
    assert!(d(&far) > d(&near) + 3.0);
}

#[test]
fn model_writes_world_geometry() {
    let (code, out, err) = run(
        &["model", "--q1", "-0.5,0,0,0,0,0", "--q2=-0.1,0.2,0,0,0,0"],
        "",
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 2);
    assert_eq!(arms[1]["base"][1][3], 0.6);
    assert_eq!(arms[0]["frames"].as_array().unwrap().len(), 7);
    let links = arms[0]["links"].as_array().unwrap();
    assert_eq!(
        links
            .iter()
            .map(|l| l["link"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        vec![2, 3, 4, 6]
    );
    assert_eq!(links[0]["vertices"].as_array().unwrap().len(), 8);
    assert!(links[0]["semi_axes"].is_array() && links[3]["radius"].is_number());
    // Frame 1 of arm 1 sits at the shoulder height d1 whatever q1 is.
    assert!((arms[0]["frames"][1]["origin"][2].as_f64().unwrap() - 0.67183).abs() < 1e-12);
}

#[test]
fn bad_input_names_the_line_and_fails() {
    let (a1, a2) = scenario_a(0.0);
    let good = line(&a1, &a2, ",");
    for (input, expect) in [
        (format!("{good}\n1,2,3\n"), ":2: expected 12 numbers"),
        (
            format!("{good}\n{}\n", good.replacen("0", "x", 1)),
            ":2: 'x",
        ),
        (
            format!("\n{}\n", good.replacen("0", "NaN", 1)),
            ":2: 'NaN' is not a finite number",
        ),
    ] {
        let (code, _, err) = run(&["distance"], &input);
        assert_ne!(code, 0);
        assert!(err.contains(expect), "stderr {err:?} lacks {expect:?}");
    }
    let (code, _, err) = run(&["distance", "--mode", "fast"], "");
    assert!(code != 0 && err.contains("--mode"));
    let (code, _, err) = run(&["model", "--q1", "1,2,3"], "");
    assert!(code != 0 && err.contains("expected 6 joint angles"));
}
