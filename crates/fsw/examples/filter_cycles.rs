//! Runs N filter cycles (8 gyro-cycle propagations + covariance propagation + ES update) for
//! instruction counting: run it under `valgrind --tool=callgrind` for two values of N and divide
//! the difference of the totals by the difference of N (README, Speed).

#[path = "../benches/support/synthetic.rs"]
mod synthetic;

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let mut s = synthetic::Synthetic::new(0);
    let (mut acc, mut rejected) = (0.0, 0u64);
    for _ in 0..n {
        let u = s.cycle();
        acc += u.nis;
        if !u.accepted {
            rejected += 1;
        }
    }
    println!(
        "{n} cycles, mean NIS {:.3}, rejected {rejected}, drift {:?}",
        acc / n as f64,
        s.f.drift_rad_s()
    );
}
