//! The quality index on the generated panel: factors computed from distorted images (UQI,
//! SSIM, PSNR, sharpness, noise, …), panel scores from simulated raters, and a network
//! cross-validated by source image against a ridge baseline.
//!
//! `cargo run -p fdv-nn --release --example quality_index`

use fdv_nn::{Ridge, TrainingParams, cross_validate, data, group_kfold};

fn main() -> Result<(), fdv_nn::Error> {
    let set = data::generate(32, 2, 2011)?;
    println!(
        "{} items from {} sources, factors: {}",
        set.target.len(),
        set.groups.iter().max().map_or(0, |g| g + 1),
        set.names.join(", ")
    );
    let folds = group_kfold(&set.groups, 5, 2011)?;
    let training = TrainingParams { seed: 2011, ..TrainingParams::default() };
    let nn = cross_validate(&set.features, &set.target, &folds, |x, y, t| training.fit(x, y)?.predict(t))?;
    let ridge = Ridge { alpha: 1e-3 };
    let lin = cross_validate(&set.features, &set.target, &folds, |x, y, t| ridge.fit(x, y)?.predict(t))?;
    println!("grouped 5-fold CV: network RMSE {:.3}, Pearson {:.3}", nn.rmse, nn.pearson);
    println!("                   ridge   RMSE {:.3}, Pearson {:.3}", lin.rmse, lin.pearson);
    Ok(())
}
