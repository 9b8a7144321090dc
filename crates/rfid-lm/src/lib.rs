//! RFID tag localisation from received signal strength, and tracking of tagged people.
//!
//! Readers at `$a_i$` measure a tag's power with log-distance path loss and log-normal shadowing,
//! ```math
//! \mathrm{RSS}_i = P_0 - 10\,n\log_{10}\frac{\lVert x - a_i\rVert}{d_0} + \varepsilon_i,
//! \qquad \varepsilon_i \sim \mathcal N(0, \sigma^2).
//! ```
//! The position is the weighted least-squares solution found by Levenberg–Marquardt, with the
//! covariance `$(J^\top J)^{-1}$`; the fixes are measurements for the GM-PHD filter of the
//! `gmphd` crate (J. Chen, Paper IV).
//!
//! | concept | items |
//! | --- | --- |
//! | radio | [`PathLoss`], [`Reader`], [`Layout`], [`ReadParams`], [`ReadConfig`], [`simulate_readings`] |
//! | a room that is not the model ([`channel`]) | [`Channel`], [`ChannelParams`], [`ChannelConfig`], [`Bodies`], [`Wall`], [`MAX_FIELD_NODES`] |
//! | solver | [`LevenbergMarquardt`], [`Damping`], [`SCALE_FLOOR`], [`LeastSquaresProblem`], [`Minimization`], [`Termination`], [`numeric_jacobian`] |
//! | localisation | [`Localiser`], [`Start`] (its multi-start explored to [`COARSE_TOLERANCE`]), [`Fix`] |
//! | a robust fit: loss, rejection, inflation ([`robust`]) | [`Loss`], [`RobustParams`], [`RobustConfig`] |
//! | calibration | [`calibrate_global`], [`calibrate_per_reader`], [`Reference`], [`Calibration`] |
//! | the physical limit | [`crlb`], [`crlb_rmse`] |
//! | tracking | [`RfidTracker`], [`Labelling`], [`TrackerParams`], [`TrackerConfig`], [`TaggedEstimate`], [`Scan`] |
//! | naming floor tracks by tag (also the system's fusion tracker's) | [`TagVotes`], [`NamingParams`], [`Naming`], [`Renaming`], [`floor_model`], [`floor_birth`], [`RFID_SENSOR`] |
//!
//! # Example
//! ```
//! use rfid_lm::{Layout, Localiser, PathLoss, ReadConfig, simulate_readings};
//! use rfid_lm::imss_core::{TagId, nalgebra::Point3};
//! use rand::SeedableRng;
//! use rand_chacha::ChaCha12Rng;
//!
//! let model = PathLoss::new(-40.0, 1.0, 2.2, 2.0)?;
//! let corners = [(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)].map(|(x, y)| Point3::new(x, y, 2.5));
//! let layout = Layout::with_model(&corners, model)?;
//! let tag = Point3::new(2.0, 3.0, 1.0);
//! let mut rng = ChaCha12Rng::seed_from_u64(1);
//! let readings = simulate_readings(&layout, TagId(7), &tag, 0.0, &ReadConfig::default(), &mut rng)?;
//! let fix = Localiser::<2>::new(layout, 1.0)?.locate(&readings)?;
//! assert!(fix.termination.converged());
//! assert!((fix.position - tag.xy().coords).norm() < 2.0);
//! # Ok::<(), rfid_lm::Error>(())
//! ```
//!
//! # Against the field's solver
//! On the recorded readings of `xtask/peers/data/` (500 tags at 1 m in a 6 × 5 m room, readers
//! at 2.5 m, σ = 2 dB), SciPy 1.17's `least_squares(method="lm")` (MINPACK) and
//! `Localiser::<3>` from the same start end at the same cost, or ours lower, on every tag
//! (`cargo xtask validate` claims `rfid.localisation3d.scipy_*`). The default localiser's
//! RMSE, 1.44 m (4 readers) and 0.84 m (8 readers), is below SciPy's 1.46 and 0.87 m, which
//! puts 72 and 11 of the 500 fixes above the ceiling. A 3-D solve takes 3.3–3.6 µs (criterion,
//! `benches/solve.rs`) against SciPy's 0.34–0.39 ms, about 100 times less; the robust 3-D
//! localisation, 27 starts, 80–100 µs.
//!
//! # In a room that is not the model
//! [`channel`] simulates what the localiser does not assume: spatially correlated shadowing
//! (Gudmundson), each reader's own path loss, walls, other people's bodies and the wearer's,
//! multipath outliers. [`robust`] is what the localiser does about it: a robust loss by IRLS,
//! per-reader outlier rejection and a covariance inflated from the residuals
//! ([`RobustParams::room`]). In `cargo xtask validate`'s simulated room (claims
//! `mismatch.rfid.*`: 8 readers in 6 × 5 m, 100 rooms × 40 worn tags):
//!
//! - calibrating per reader on 30 reference spots removes the readers' own path loss: RMSE
//!   1.03 × the true channel's √CRLB, 1.46 × without calibration;
//! - with multipath outliers the robust fit lowers the RMSE from 1.342 to 1.304 m (interval
//!   over rooms −0.053 to −0.024 m); in the whole room, where the wearer's body dominates,
//!   from 1.899 to 1.882 m;
//! - calibrated *with the reference tag worn* (the installer wears it and faces a random way at
//!   each spot), the robust fit's 95 % ellipse covers the truth in 95.0 % of fixes; calibrated
//!   on a stand, away from any body, in 74 %: the wearer's body is then outside the σ.
//!
//! The RMSE rises from 1.7 to 2.4 m as the shadowing grows from 0 to 8 dB; the bound of the
//! true channel (shadowing and fading only) from 0.62 to 2.56 m, so the efficiency loss to it
//! falls from 2.8 to 0.9 as the shadowing comes to dominate the wearer's body (the bounded
//! fit then beats the unbiased bound). The report's table `mismatch-rfid-sweep` has every cell.
//!
//! # Where we depart from the thesis
//! Paper IV's own settings are not available; the solver, its robust start and the tag
//! labelling of tracks are ours. The LM solver lives in its own crate, `imss-lm` (re-exported
//! here), generic over the number of unknowns (`Const<N>` or `Dyn`), so that `fdv-nn` trains
//! its network with it without depending on this crate.
//!
//! # References
//! - J. Chen et al., "RFID multi-target tracking using the probability hypothesis density
//!   algorithm for a health care application", ICST IT Revolutions 2011 (Paper IV).
//! - N. Patwari et al., "Relative location estimation in wireless sensor networks", IEEE TSP
//!   51(8), 2003 (the CRLB).
//! - J. Nocedal, S. Wright, *Numerical Optimization*, 2nd ed., §10.3.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    calibrate::{Calibration, Reference, calibrate_global, calibrate_per_reader},
    channel::{Bodies, Channel, ChannelConfig, ChannelParams, MAX_FIELD_NODES, Wall},
    crlb::{crlb, crlb_rmse},
    error::{Error, Result},
    locate::{COARSE_TOLERANCE, Fix, Localiser, Start},
    naming::{Naming, NamingParams, RFID_SENSOR, Renaming, TagVotes, floor_birth, floor_model},
    radio::{Layout, PathLoss, ReadConfig, ReadParams, Reader, simulate_readings},
    robust::{Loss, RobustConfig, RobustParams},
    track::{Labelling, RfidTracker, Scan, TaggedEstimate, TrackerConfig, TrackerParams},
};
pub use imss_core::{self, nalgebra};
/// The solver, from `imss-lm` (re-exported so that a localiser's solver can be configured
/// without a second dependency).
pub use imss_lm::{
    self, Bounds, Control, Damping, Iterate, LeastSquaresProblem, LevenbergMarquardt, Minimization, SCALE_FLOOR,
    Termination, numeric_jacobian,
};

mod calibrate;
pub mod channel;
mod crlb;
mod error;
mod locate;
pub mod naming;
mod radio;
pub mod robust;
mod track;
