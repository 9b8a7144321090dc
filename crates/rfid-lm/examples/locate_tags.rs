//! Tags located from the signal strengths that four ceiling-corner readers report, by
//! Levenberg–Marquardt on the log-distance path-loss model within the room's floor, each fix
//! beside the Cramér–Rao bound of its position.
//!
//! `cargo run -p rfid-lm --example locate_tags`

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rfid_lm::imss_core::{
    TagId,
    nalgebra::{Point3, Vector2},
};
use rfid_lm::{Layout, Localiser, PathLoss, ReadConfig, crlb_rmse, simulate_readings};

fn main() -> Result<(), rfid_lm::Error> {
    let model = PathLoss::new(-40.0, 1.0, 2.2, 2.0)?; // P0 = −40 dBm at 1 m, n = 2.2, σ = 2 dB
    let corners = [(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)].map(|(x, y)| Point3::new(x, y, 2.5));
    let layout = Layout::with_model(&corners, model)?;
    // Tags at 1 m (height known); fixes kept on the 6 × 5 m floor.
    let localiser =
        Localiser::<2>::new(layout.clone(), 1.0)?.with_bounds(Vector2::new(0.0, 0.0), Vector2::new(6.0, 5.0))?;
    let mut rng = ChaCha12Rng::seed_from_u64(3);
    println!("{:>12} {:>16} {:>10} {:>10}", "tag at (m)", "fix (m)", "error (m)", "CRLB (m)");
    for (i, (x, y)) in [(1.0, 1.0), (3.0, 2.5), (5.0, 4.0), (2.0, 4.5)].into_iter().enumerate() {
        let tag = Point3::new(x, y, 1.0);
        let readings = simulate_readings(&layout, TagId(i as u64), &tag, 0.0, &ReadConfig::default(), &mut rng)?;
        let fix = localiser.locate(&readings)?;
        let error = (fix.position.x - x).hypot(fix.position.y - y);
        let bound = crlb_rmse::<2>(&layout, &tag).map_or("–".to_owned(), |b| format!("{b:.2}"));
        println!(
            "{:>12} {:>16} {error:>10.2} {bound:>10}",
            format!("({x}, {y})"),
            format!("({:.2}, {:.2})", fix.position.x, fix.position.y)
        );
    }
    Ok(())
}
