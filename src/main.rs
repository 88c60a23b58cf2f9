//! `dual-arm-guard`: offline distance checks and geometry dumps for the two-arm PUMA 560 cell.
//!
//! Its JSON output is a contract other tools read: the keys below do not change.

use dual_arm_guard::guard::{self, Data, DistanceMode, GuardConfig, Model, Separation};
use dual_arm_guard::robot::puma560::{BasePose, DOF};
use dual_arm_guard::Vec3;
use std::fmt::Write as _;
use std::io::{self, BufRead, Write};
use std::process::ExitCode;

const USAGE: &str = "\
dual-arm-guard: mutual collision distance of two PUMA 560 arms

USAGE:
  dual-arm-guard distance [FILE] [--mode hierarchical|all-pairs|both] [--base2 x,y,z[,yaw]]
      Reads configurations, 12 numbers a line (q1 then q2, rad; comma or space separated;
      '#' comments and blank lines skipped) from FILE or stdin; writes one JSON object a line:
      {\"d\", \"p1\", \"p2\", \"link1\", \"link2\", \"gjk_calls\", \"collision\"} (world frame, m).
  dual-arm-guard model --q1 a,b,c,d,e,f --q2 a,b,c,d,e,f [--base2 x,y,z[,yaw]]
      Writes the world-frame geometry of both arms as one JSON object.
  dual-arm-guard --help | --version

Arm 1 stands at the world origin; arm 2 at --base2 (default 0,0.6,0, yaw 0 rad).";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("dual-arm-guard: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &[String]) -> Result<(), String> {
    let Some(cmd) = args.first() else {
        return Err(format!("missing command\n\n{USAGE}"));
    };
    let opts = Options::parse(&args[1..])?;
    match cmd.as_str() {
        "distance" => distance(&opts),
        "model" => model(&opts),
        "-h" | "--help" | "help" => {
            println!("{USAGE}");
            Ok(())
        }
        "-V" | "--version" => {
            println!("dual-arm-guard {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        other => Err(format!("unknown command '{other}'\n\n{USAGE}")),
    }
}

#[derive(Default)]
struct Options {
    file: Option<String>,
    mode: Option<String>,
    base2: Option<BasePose>,
    q1: Option<[f64; DOF]>,
    q2: Option<[f64; DOF]>,
}

impl Options {
    fn parse(args: &[String]) -> Result<Self, String> {
        let mut o = Options::default();
        let mut i = 0;
        while i < args.len() {
            let a = &args[i];
            // `--key=value` and `--key value` both work; the value may start with '-'.
            let (key, inline) = match a.split_once('=') {
                Some((k, v)) if a.starts_with("--") => (k, Some(v.to_string())),
                _ => (a.as_str(), None),
            };
            let mut value = |name: &str| -> Result<String, String> {
                if let Some(v) = inline.clone() {
                    return Ok(v);
                }
                i += 1;
                args.get(i)
                    .cloned()
                    .ok_or_else(|| format!("{name} needs a value"))
            };
            match key {
                "--mode" => o.mode = Some(value("--mode")?),
                "--base2" => o.base2 = Some(parse_base(&value("--base2")?)?),
                "--q1" => o.q1 = Some(parse_joints("--q1", &value("--q1")?)?),
                "--q2" => o.q2 = Some(parse_joints("--q2", &value("--q2")?)?),
                _ if key.starts_with("--") => return Err(format!("unknown option '{key}'")),
                _ if o.file.is_none() => o.file = Some(a.clone()),
                _ => return Err(format!("unexpected argument '{a}'")),
            }
            i += 1;
        }
        Ok(o)
    }

    fn model(&self) -> Result<Model, String> {
        let mut cfg = GuardConfig::default();
        if let Some(b) = self.base2 {
            cfg.base2 = b;
        }
        Model::new(cfg).map_err(|e| e.to_string())
    }
}

fn parse_numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("'{t}' is not a finite number")),
            Err(_) => Err(format!("'{t}' is not a number")),
        })
        .collect()
}

fn parse_joints(name: &str, text: &str) -> Result<[f64; DOF], String> {
    let v = parse_numbers(text).map_err(|e| format!("{name}: {e}"))?;
    v.as_slice()
        .try_into()
        .map_err(|_| format!("{name}: expected 6 joint angles, got {}", v.len()))
}

fn parse_base(text: &str) -> Result<BasePose, String> {
    let v = parse_numbers(text).map_err(|e| format!("--base2: {e}"))?;
    match v.as_slice() {
        [x, y, z] => Ok(BasePose::new(*x, *y, *z, 0.0)),
        [x, y, z, yaw] => Ok(BasePose::new(*x, *y, *z, *yaw)),
        _ => Err(format!(
            "--base2: expected x,y,z[,yaw], got {} numbers",
            v.len()
        )),
    }
}

fn distance(opts: &Options) -> Result<(), String> {
    let modes: &[DistanceMode] = match opts.mode.as_deref().unwrap_or("hierarchical") {
        "hierarchical" => &[DistanceMode::Hierarchical],
        "all-pairs" => &[DistanceMode::AllPairs],
        "both" => &[DistanceMode::Hierarchical, DistanceMode::AllPairs],
        m => {
            return Err(format!(
                "--mode: expected hierarchical, all-pairs or both, got '{m}'"
            ))
        }
    };
    let model = opts.model()?;
    let mut data = Data::new(&model);
    let reader: Box<dyn BufRead> = match &opts.file {
        Some(path) => Box::new(io::BufReader::new(
            std::fs::File::open(path).map_err(|e| format!("cannot open '{path}': {e}"))?,
        )),
        None => Box::new(io::stdin().lock()),
    };
    let name = opts.file.as_deref().unwrap_or("<stdin>");
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    let mut line_buf = String::new();
    for (n, line) in reader.lines().enumerate() {
        let line = line.map_err(|e| format!("{name}: read error: {e}"))?;
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let v = parse_numbers(content).map_err(|e| format!("{name}:{}: {e}", n + 1))?;
        if v.len() != 2 * DOF {
            return Err(format!(
                "{name}:{}: expected 12 numbers (q1 then q2), got {}",
                n + 1,
                v.len()
            ));
        }
        line_buf.clear();
        let result = |mode, data: &mut Data| {
            guard::distance_only(&model, data, &v[..DOF], &v[DOF..], mode)
                .map_err(|e| format!("{name}:{}: {e}", n + 1))
        };
        if modes.len() == 1 {
            separation_json(&mut line_buf, &result(modes[0], &mut data)?);
        } else {
            line_buf.push_str("{\"hierarchical\": ");
            separation_json(&mut line_buf, &result(modes[0], &mut data)?);
            line_buf.push_str(", \"all_pairs\": ");
            separation_json(&mut line_buf, &result(modes[1], &mut data)?);
            line_buf.push('}');
        }
        writeln!(out, "{line_buf}").map_err(|e| e.to_string())?;
    }
    out.flush().map_err(|e| e.to_string())
}

fn num(s: &mut String, x: f64) {
    // `{:?}` is the shortest representation that round-trips, and valid JSON for finite values.
    let _ = write!(s, "{x:?}");
}

fn vec3(s: &mut String, v: &Vec3) {
    s.push('[');
    for k in 0..3 {
        if k > 0 {
            s.push_str(", ");
        }
        num(s, v[k]);
    }
    s.push(']');
}

fn separation_json(s: &mut String, r: &Separation) {
    s.push_str("{\"d\": ");
    num(s, r.distance);
    s.push_str(", \"p1\": ");
    vec3(s, &r.p1);
    s.push_str(", \"p2\": ");
    vec3(s, &r.p2);
    let _ = write!(
        s,
        ", \"link1\": {}, \"link2\": {}, \"gjk_calls\": {}, \"collision\": {}}}",
        r.link1, r.link2, r.gjk_calls, r.collision
    );
}

fn model(opts: &Options) -> Result<(), String> {
    let q1 = opts.q1.ok_or("model needs --q1")?;
    let q2 = opts.q2.ok_or("model needs --q2")?;
    let model = opts.model()?;
    let mut data = Data::new(&model);
    guard::distance_only(&model, &mut data, &q1, &q2, DistanceMode::AllPairs)
        .map_err(|e| e.to_string())?;
    let mut s = String::from("{\"arms\": [");
    for arm in 0..2 {
        if arm > 0 {
            s.push_str(", ");
        }
        let base = model.base(arm);
        let (r, o) = (base.rotation(), base.origin());
        s.push_str("{\"base\": [");
        for row in 0..4 {
            if row > 0 {
                s.push_str(", ");
            }
            let v = if row < 3 {
                [r[(row, 0)], r[(row, 1)], r[(row, 2)], o[row]]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            };
            s.push('[');
            for (c, x) in v.iter().enumerate() {
                if c > 0 {
                    s.push_str(", ");
                }
                num(&mut s, *x);
            }
            s.push(']');
        }
        s.push_str("], \"frames\": [");
        let frames = data.frames[arm];
        for i in 0..=DOF {
            if i > 0 {
                s.push_str(", ");
            }
            s.push_str("{\"origin\": ");
            vec3(&mut s, &frames.origin[i]);
            s.push_str(", \"z\": ");
            vec3(&mut s, &frames.z(i));
            s.push_str(", \"R\": [");
            for row in 0..3 {
                if row > 0 {
                    s.push_str(", ");
                }
                vec3(&mut s, &frames.rot[i].row(row).transpose());
            }
            s.push_str("]}");
        }
        s.push_str("], \"links\": [");
        for (k, body) in model.bodies().iter().enumerate() {
            if k > 0 {
                s.push_str(", ");
            }
            let _ = write!(s, "{{\"link\": {}, \"vertices\": [", body.link);
            for (vi, v) in data.world_vertices(&model, arm, k).iter().enumerate() {
                if vi > 0 {
                    s.push_str(", ");
                }
                vec3(&mut s, v);
            }
            s.push_str("], \"axis\": [");
            let coarse = data.world_coarse(arm, k);
            let (a0, a1) = coarse.axis();
            vec3(&mut s, &a0);
            s.push_str(", ");
            vec3(&mut s, &a1);
            s.push(']');
            match coarse {
                dual_arm_guard::geometry::primitives::Coarse::Cylinder(c) => {
                    s.push_str(", \"semi_axes\": [");
                    num(&mut s, c.l);
                    s.push_str(", ");
                    num(&mut s, c.s);
                    s.push(']');
                }
                dual_arm_guard::geometry::primitives::Coarse::Sphere(sp) => {
                    s.push_str(", \"radius\": ");
                    num(&mut s, sp.radius);
                }
            }
            s.push('}');
        }
        s.push_str("]}");
    }
    s.push_str("]}");
    println!("{s}");
    Ok(())
}
