use dual_arm_guard::guard::{self, Data, GuardConfig, Model};
fn main() {
    let which = std::env::args().nth(1).unwrap_or("random".into());
    let model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let mut seed = 1u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / (1u64 << 53) as f64
    };
    use dual_arm_guard::robot::puma560::{Q_MAX, Q_MIN};
    let configs: Vec<([f64; 6], [f64; 6])> = (0..1000)
        .map(|_| {
            let mut a = [0.0; 6];
            let mut b = [0.0; 6];
            for i in 0..6 {
                a[i] = Q_MIN[i] + (Q_MAX[i] - Q_MIN[i]) * rnd();
                b[i] = Q_MIN[i] + (Q_MAX[i] - Q_MIN[i]) * rnd();
            }
            (a, b)
        })
        .collect();
    let dq = [0.26, 0.1, -0.1, 0.2, 0.0, 0.3];
    let t = std::time::Instant::now();
    let mut n = 0;
    while t.elapsed().as_secs_f64() < 8.0 {
        for k in 0..1000 {
            let (q1, q2) = if which == "random" {
                configs[k]
            } else {
                let [q1, _, q2, _] = dual_arm_guard::testkit::scenario_a::inputs(k as f64 * 0.01);
                (q1, q2)
            };
            std::hint::black_box(guard::step(&model, &mut data, 1e-3, &q1, &dq, &q2, &dq).unwrap());
            n += 1;
        }
    }
    eprintln!("{} ns/step", t.elapsed().as_nanos() as f64 / n as f64);
}
