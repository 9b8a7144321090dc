//! Scenario files: a linear-Gaussian model with per-scan measurements (and optional truth),
//! in the JSON layout of the Vo–Ma benchmark, and running the filter on them.
//!
//! ```text
//! {"model": {"name"?, "K"?, "state_order"?, "seed"?,
//!            "dim_x", "dim_z", "dt", "F", "Q", "H", "R", "p_d", "p_s", "clutter_rate",
//!            "clutter_region": [[lo, hi], ...], "birth": [{"w", "m", "P"}],
//!            "birth_from_measurements"?: {"w", "threshold", "P"},
//!            "filter": {"prune", "merge", "max_components", "gate_sq_mahalanobis", "extract_w",
//!                       "label_memory"?, "relabel_gate"?, "confirm"?, "confirm_within"?,
//!                       "deletion"?: {"rule": "misses", "max"} | {"rule": "m_of_n", "m", "n"}
//!                                    | {"rule": "weight", "min"}},
//!            "ospa": {"c", "p", "position_idx"}, "mot"?: {"zero_distance"}},
//!  "steps": [{"k", "t", "truth": [{"id", "x"}], "measurements": [{"z"}]}]}
//! ```
//! Supported dimensions (`dim_x`, `dim_z`): (2, 1), (4, 2), (6, 3), (2, 2), (3, 3). Fields
//! marked `?` are optional (`gate_sq_mahalanobis` too: no gate when absent; `ospa`: no
//! scoring); a field the layout does not have is an error, so a misspelt one is never
//! silently a default. Errors name the field by its path in the file (`model.birth[2].P`).
//!
//! The track-management settings of `filter` default to [`GmPhdParams::default`]'s (no
//! coasting, labels remembered 10 scans, confirmed after 2 extractions). With
//! `birth_from_measurements`, every measurement that existing tracks explain less than
//! `threshold` proposes a birth term of weight `w (1 − explained)` for the next scan
//! ([`crate::MeasurementBirth`]), its mean the state that `H` maps onto the measurement
//! (`$H^\top (H H^\top)^{-1} z$`, the unmeasured entries 0) and its covariance `P`; `birth`
//! may then be empty. With truth and `ospa`, the output is also scored by CLEAR MOT, IDF1 and
//! HOTA on the position entries, with TrackEval's Euclidean similarity of zero distance
//! `mot.zero_distance` (default: the OSPA cut-off `c`, so that pairs within `c / 2` match).

use std::time::Instant;

use imss_core::nalgebra::{SMatrix, SVector};
use imss_core::{Gaussian, LinearMeasurement, SensorId, check};
use serde::{Deserialize, Serialize};

use crate::birth::MeasurementBirth;
use crate::error::{Error, Result};
use crate::filter::GmPhd;
use crate::metrics::MotScores;
use crate::metrics::ospa::{gospa, ospa};
use crate::metrics::sequence::MotSequence;
use crate::metrics::tracks::TrackPoint;
use crate::motion::LinearMotion;
use crate::params::{Deletion, GmPhdParams};
use crate::sensor::{Clutter, Sensor};

/// The largest `model.filter.max_components` (and birth terms) of a scenario file.
pub const MAX_COMPONENTS: usize = 100_000;
/// The most measurements in one scan of a scenario file.
pub const MAX_MEASUREMENTS: usize = 100_000;

/// The `(dim_x, dim_z)` pairs a scenario file may have.
pub const SUPPORTED: [(usize, usize); 5] = [(2, 1), (4, 2), (6, 3), (2, 2), (3, 3)];

/// A covariance given as rows: symmetric and positive definite.
fn covariance(rows: &[Vec<f64>]) -> imss_core::Result<()> {
    let n = rows.len();
    let m = imss_core::nalgebra::DMatrix::from_fn(n, n, |i, j| rows[i][j]);
    let scale = m.amax();
    let asymmetry = (&m - m.transpose()).amax();
    if scale > 0.0 && asymmetry > 1e-9 * scale {
        return Err(imss_core::Error::NotSymmetric { field: "", asymmetry: asymmetry / scale });
    }
    if ((&m + m.transpose()) * 0.5).cholesky().is_none() {
        return Err(imss_core::Error::NotPositiveDefinite { field: "" });
    }
    Ok(())
}

/// A scenario file. Every struct of the layout rejects fields it does not know, so a misspelt
/// setting (`gate_sq_mahalanobs`) is an error, not a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// The model block.
    pub model: ModelSpec,
    /// The scans.
    pub steps: Vec<StepSpec>,
}

/// The model block of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case, missing_docs)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    #[serde(default)]
    pub name: Option<String>,
    /// The number of scans the file was made with (informative).
    #[serde(default, rename = "K")]
    pub scans: Option<u64>,
    /// The names of the state entries, comma-separated (informative).
    #[serde(default)]
    pub state_order: Option<String>,
    /// The seed the file was made with (informative).
    #[serde(default)]
    pub seed: Option<u64>,
    pub dim_x: usize,
    pub dim_z: usize,
    pub dt: f64,
    pub F: Vec<Vec<f64>>,
    pub Q: Vec<Vec<f64>>,
    pub H: Vec<Vec<f64>>,
    pub R: Vec<Vec<f64>>,
    pub p_d: f64,
    pub p_s: f64,
    pub clutter_rate: f64,
    pub clutter_region: Vec<[f64; 2]>,
    pub birth: Vec<BirthSpec>,
    #[serde(default)]
    pub birth_from_measurements: Option<MeasurementBirthSpec>,
    pub filter: FilterSpec,
    #[serde(default)]
    pub ospa: Option<OspaSpec>,
    #[serde(default)]
    pub mot: Option<MotSpec>,
}

/// Measurement-driven birth: weight, explanation threshold and the born state's covariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case, missing_docs)]
#[serde(deny_unknown_fields)]
pub struct MeasurementBirthSpec {
    pub w: f64,
    pub threshold: f64,
    pub P: Vec<Vec<f64>>,
}

/// CLEAR MOT, IDF1 and HOTA settings: the zero distance of the Euclidean similarity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct MotSpec {
    pub zero_distance: f64,
}

/// One static birth term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case, missing_docs)]
#[serde(deny_unknown_fields)]
pub struct BirthSpec {
    pub w: f64,
    pub m: Vec<f64>,
    pub P: Vec<Vec<f64>>,
}

/// Filter settings of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    pub prune: f64,
    pub merge: f64,
    pub max_components: usize,
    #[serde(default)]
    pub gate_sq_mahalanobis: Option<f64>,
    pub extract_w: f64,
    #[serde(default)]
    pub label_memory: Option<usize>,
    #[serde(default)]
    pub relabel_gate: Option<f64>,
    #[serde(default)]
    pub confirm: Option<usize>,
    #[serde(default)]
    pub confirm_within: Option<usize>,
    #[serde(default)]
    pub deletion: Option<Deletion>,
}

/// Metric settings: cut-off, order, and which state entries are the position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct OspaSpec {
    pub c: f64,
    pub p: f64,
    pub position_idx: Vec<usize>,
}

/// One scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    #[serde(default)]
    pub k: Option<u64>,
    pub t: f64,
    #[serde(default)]
    pub truth: Option<Vec<TruthSpec>>,
    pub measurements: Vec<MeasurementSpec>,
}

/// A true state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct TruthSpec {
    pub id: u64,
    pub x: Vec<f64>,
}

/// A measurement (`src`, when present, is for analysis and never read by the filter).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSpec {
    pub z: Vec<f64>,
    #[serde(default)]
    pub src: Option<i64>,
}

/// The filter's output on a scenario, per scan and in summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackOutput {
    /// Per scan.
    pub steps: Vec<TrackStep>,
    /// Over the run.
    pub summary: TrackSummary,
}

/// One scan of [`TrackOutput`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct TrackStep {
    pub k: u64,
    pub t: f64,
    pub estimates: Vec<EstimateOut>,
    pub ospa: Option<f64>,
    pub gospa: Option<f64>,
}

/// One estimate of [`TrackStep`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct EstimateOut {
    pub label: u64,
    /// The compact track number of a confirmed estimate ([`crate::Estimate::track`]).
    pub track: Option<u64>,
    pub x: Vec<f64>,
    pub w: f64,
    pub confirmed: bool,
    pub coasting: bool,
}

/// Summary of [`TrackOutput`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct TrackSummary {
    pub ospa_mean: Option<f64>,
    pub gospa_mean: Option<f64>,
    /// Distinct labels extracted over the run.
    pub labels: usize,
    /// CLEAR MOT, IDF1 and HOTA of the estimates that OSPA scores (with truth and `ospa`).
    pub mot: Option<MotSummary>,
    /// Wall time of the filter loop per scan (seconds), metrics excluded.
    pub seconds_per_step: f64,
}

/// The field's tracking scores of a run, at TrackEval's defaults ([`crate::MotScores`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct MotSummary {
    pub mota: f64,
    /// Mean distance of the matched pairs (the state's units).
    pub motp: f64,
    pub id_switches: usize,
    pub idf1: f64,
    pub hota: f64,
    pub det_a: f64,
    pub ass_a: f64,
    /// The zero distance of the similarity (pairs within half of it match).
    pub zero_distance: f64,
}

impl MotSummary {
    /// The summary of a sequence's scores.
    pub fn of(s: &crate::MotScores, zero_distance: f64) -> Self {
        Self {
            mota: s.clear.mota(),
            motp: s.clear.motp_distance(),
            id_switches: s.clear.id_switches,
            idf1: s.identity.idf1(),
            hota: s.hota.score(),
            det_a: s.hota.det_a(),
            ass_a: s.hota.ass_a(),
            zero_distance,
        }
    }
}

/// A scenario error at `path`.
fn scenario(path: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Scenario { path: path.into(), reason: reason.into() }
}

impl ScenarioFile {
    /// Parses and validates a scenario.
    ///
    /// # Errors
    /// [`Error::Scenario`] for malformed JSON, missing fields or wrong types, naming the field's
    /// path (`model.dim_x`), and the
    /// errors of [`ScenarioFile::validate`].
    pub fn from_json(text: &str) -> Result<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let s: Self = serde_path_to_error::deserialize(de)
            .map_err(|e| Error::Scenario { path: e.path().to_string(), reason: e.inner().to_string() })?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every field: probabilities, rates, dimensions, covariances, metric settings,
    /// time order. An error names the field as the file writes it (`model.birth[2].P`,
    /// `steps[14].measurements[3].z`).
    ///
    /// # Errors
    /// The first bad field, by its path in the file.
    pub fn validate(&self) -> Result<()> {
        let m = &self.model;
        let at = |path: String| move |e: imss_core::Error| Error::from(e.at(path));
        check::probability("model.p_d", m.p_d)?;
        check::probability("model.p_s", m.p_s)?;
        check::non_negative("model.clutter_rate", m.clutter_rate)?;
        check::positive("model.dt", m.dt)?;
        let dims = |field: &str, rows: &Vec<Vec<f64>>, r: usize, c: usize| -> Result<()> {
            if rows.len() != r {
                let e = imss_core::Error::DimensionMismatch { field: "", expected: r, found: rows.len() };
                return Err(at(field.to_owned())(e));
            }
            for (i, row) in rows.iter().enumerate() {
                if row.len() != c {
                    let e = imss_core::Error::DimensionMismatch { field: "", expected: c, found: row.len() };
                    return Err(at(format!("{field}[{i}]"))(e));
                }
                check::all_finite("", row.iter()).map_err(at(format!("{field}[{i}]")))?;
            }
            Ok(())
        };
        if !SUPPORTED.contains(&(m.dim_x, m.dim_z)) {
            return Err(scenario(
                "model.dim_x",
                format!("dim_x = {}, dim_z = {}: supported (dim_x, dim_z) are {SUPPORTED:?}", m.dim_x, m.dim_z),
            ));
        }
        dims("model.F", &m.F, m.dim_x, m.dim_x)?;
        dims("model.Q", &m.Q, m.dim_x, m.dim_x)?;
        dims("model.H", &m.H, m.dim_z, m.dim_x)?;
        dims("model.R", &m.R, m.dim_z, m.dim_z)?;
        if m.clutter_region.len() != m.dim_z {
            let e = imss_core::Error::DimensionMismatch { field: "", expected: m.dim_z, found: m.clutter_region.len() };
            return Err(at("model.clutter_region".into())(e));
        }
        for (i, [lo, hi]) in m.clutter_region.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(scenario(
                    format!("model.clutter_region[{i}]"),
                    format!("[{}, {}] is not an interval", imss_core::Shown(*lo), imss_core::Shown(*hi)),
                ));
            }
        }
        if m.birth.is_empty() && m.birth_from_measurements.is_none() {
            return Err(Error::EmptyBirth);
        }
        if let Some(b) = &m.birth_from_measurements {
            check::probability("", b.w).map_err(at("model.birth_from_measurements.w".into()))?;
            check::probability("", b.threshold).map_err(at("model.birth_from_measurements.threshold".into()))?;
            dims("model.birth_from_measurements.P", &b.P, m.dim_x, m.dim_x)?;
            covariance(&b.P).map_err(at("model.birth_from_measurements.P".into()))?;
            let h = imss_core::nalgebra::DMatrix::from_fn(m.dim_z, m.dim_x, |i, j| m.H[i][j]);
            if (&h * h.transpose()).cholesky().is_none() {
                return Err(scenario(
                    "model.birth_from_measurements",
                    "H H^T is singular: no state maps onto a measurement",
                ));
            }
        }
        if let Some(spec) = &m.mot {
            check::positive("", check::finite("", spec.zero_distance).map_err(at("model.mot.zero_distance".into()))?)
                .map_err(at("model.mot.zero_distance".into()))?;
        }
        for (i, b) in m.birth.iter().enumerate() {
            check::non_negative("", b.w).map_err(at(format!("model.birth[{i}].w")))?;
            if b.m.len() != m.dim_x {
                let e = imss_core::Error::DimensionMismatch { field: "", expected: m.dim_x, found: b.m.len() };
                return Err(at(format!("model.birth[{i}].m"))(e));
            }
            check::all_finite("", b.m.iter()).map_err(at(format!("model.birth[{i}].m")))?;
            dims(&format!("model.birth[{i}].P"), &b.P, m.dim_x, m.dim_x)?;
            covariance(&b.P).map_err(at(format!("model.birth[{i}].P")))?;
        }
        covariance(&m.R).map_err(at("model.R".into()))?;
        if let Some(o) = &m.ospa {
            crate::metrics::ospa::check_params(o.c, o.p).map_err(|e| {
                let name = if e.field() == "c" { "model.ospa.c" } else { "model.ospa.p" };
                Error::from(e.at(name))
            })?;
            if o.position_idx.is_empty() || o.position_idx.len() > 3 {
                return Err(scenario(
                    "model.ospa.position_idx",
                    format!(
                        "{} entries; the metric is scored on 1 to 3 position entries of the state",
                        o.position_idx.len()
                    ),
                ));
            }
            for (k, &i) in o.position_idx.iter().enumerate() {
                if i >= m.dim_x {
                    let e = imss_core::Error::OutOfRange {
                        field: "",
                        value: i as f64,
                        min: 0.0,
                        max: (m.dim_x - 1) as f64,
                    };
                    return Err(at(format!("model.ospa.position_idx[{k}]"))(e));
                }
                if o.position_idx[..k].contains(&i) {
                    return Err(scenario(
                        format!("model.ospa.position_idx[{k}]"),
                        format!("state entry {i} given twice"),
                    ));
                }
            }
        }
        let f = &m.filter;
        check::in_range("", f.prune, 0.0, 1.0).map_err(at("model.filter.prune".into()))?;
        check::non_negative("", f.merge).map_err(at("model.filter.merge".into()))?;
        if f.max_components == 0 || f.max_components > MAX_COMPONENTS {
            return Err(scenario(
                "model.filter.max_components",
                format!("{} must lie in 1..={MAX_COMPONENTS}", f.max_components),
            ));
        }
        if m.birth.len() > MAX_COMPONENTS {
            return Err(scenario(
                "model.birth",
                format!("{} terms, above the bound of {MAX_COMPONENTS}", m.birth.len()),
            ));
        }
        if let Some(g) = f.gate_sq_mahalanobis {
            check::positive("", g).map_err(at("model.filter.gate_sq_mahalanobis".into()))?;
        }
        check::non_negative("", f.extract_w).map_err(at("model.filter.extract_w".into()))?;
        for (k, s) in self.steps.iter().enumerate() {
            check::finite("", s.t).map_err(at(format!("steps[{k}].t")))?;
            if k > 0 && s.t <= self.steps[k - 1].t {
                let e = imss_core::Error::NonMonotonicTime {
                    field: "",
                    index: k,
                    earlier: self.steps[k - 1].t,
                    later: s.t,
                };
                return Err(at(format!("steps[{k}].t"))(e));
            }
            if s.measurements.len() > MAX_MEASUREMENTS {
                return Err(scenario(
                    format!("steps[{k}].measurements"),
                    format!("{} in one scan, above the bound of {MAX_MEASUREMENTS}", s.measurements.len()),
                ));
            }
            for (j, z) in s.measurements.iter().enumerate() {
                if z.z.len() != m.dim_z {
                    let e = imss_core::Error::DimensionMismatch { field: "", expected: m.dim_z, found: z.z.len() };
                    return Err(at(format!("steps[{k}].measurements[{j}].z"))(e));
                }
                check::all_finite("", z.z.iter()).map_err(at(format!("steps[{k}].measurements[{j}].z")))?;
            }
            for (j, t) in s.truth.iter().flatten().enumerate() {
                if t.x.len() != m.dim_x {
                    let e = imss_core::Error::DimensionMismatch { field: "", expected: m.dim_x, found: t.x.len() };
                    return Err(at(format!("steps[{k}].truth[{j}].x"))(e));
                }
                check::all_finite("", t.x.iter()).map_err(at(format!("steps[{k}].truth[{j}].x")))?;
            }
        }
        Ok(())
    }

    /// The filter parameters of the file (with this crate's defaults for what it does not set).
    ///
    /// # Errors
    /// Invalid values.
    pub fn params(&self) -> Result<GmPhdParams> {
        let f = &self.model.filter;
        let d = GmPhdParams::default();
        let p = d
            .survival(self.model.p_s)
            .prune(f.prune)
            .merge(f.merge)
            .cap(f.max_components)
            .gate(f.gate_sq_mahalanobis)
            .extract(f.extract_w)
            .label_memory(f.label_memory.unwrap_or(d.label_memory))
            .relabel_gate(f.relabel_gate.or(d.relabel_gate))
            .confirm(f.confirm.unwrap_or(d.confirm))
            .confirm_within(f.confirm_within.or(d.confirm_within))
            .deletion(f.deletion.unwrap_or(d.deletion))
            .measurement_driven_birth(self.model.birth_from_measurements.is_some());
        // Named as the file names them.
        p.check().map_err(|e| match e {
            Error::Core(e) => {
                let name = match e.field() {
                    "survival" => "model.p_s",
                    "prune" => "model.filter.prune",
                    "merge" => "model.filter.merge",
                    "cap" => "model.filter.max_components",
                    "gate" => "model.filter.gate_sq_mahalanobis",
                    "extract" => "model.filter.extract_w",
                    "relabel_gate" => "model.filter.relabel_gate",
                    "confirm" => "model.filter.confirm",
                    "confirm_within" => "model.filter.confirm_within",
                    "deletion.m" => "model.filter.deletion.m",
                    "deletion.n" => "model.filter.deletion.n",
                    "deletion.min" => "model.filter.deletion.min",
                    other => other,
                }
                .to_owned();
                Error::from(e.at(name))
            }
            other => other,
        })?;
        Ok(p)
    }

    /// Runs the filter over the scans with `params`, scoring against the truth when present.
    ///
    /// # Errors
    /// [`Error::Scenario`] for unsupported dimensions; invalid model values.
    pub fn run(&self, params: GmPhdParams) -> Result<TrackOutput> {
        match (self.model.dim_x, self.model.dim_z) {
            (2, 1) => self.run_dims::<2, 1>(params),
            (4, 2) => self.run_dims::<4, 2>(params),
            (6, 3) => self.run_dims::<6, 3>(params),
            (2, 2) => self.run_dims::<2, 2>(params),
            (3, 3) => self.run_dims::<3, 3>(params),
            (x, z) => Err(scenario("model.dim_x", format!("unsupported dimensions dim_x = {x}, dim_z = {z}"))),
        }
    }

    fn run_dims<const S: usize, const M: usize>(&self, params: GmPhdParams) -> Result<TrackOutput> {
        let m = &self.model;
        let mat = |rows: &Vec<Vec<f64>>| SMatrix::<f64, S, S>::from_fn(|i, j| rows[i][j]);
        let named = |path: &'static str| {
            move |e: Error| match e {
                Error::Core(e) => Error::from(e.at(path)),
                other => other,
            }
        };
        let motion = LinearMotion::new(mat(&m.F), mat(&m.Q)).map_err(named("model.Q"))?;
        let h = SMatrix::<f64, M, S>::from_fn(|i, j| m.H[i][j]);
        let r = SMatrix::<f64, M, M>::from_fn(|i, j| m.R[i][j]);
        let lo = SVector::<f64, M>::from_fn(|i, _| m.clutter_region[i][0]);
        let hi = SVector::<f64, M>::from_fn(|i, _| m.clutter_region[i][1]);
        let measurement = LinearMeasurement::new(h, r).map_err(|e| Error::from(e.at("model.R")))?;
        let clutter = Clutter::uniform(m.clutter_rate, lo, hi).map_err(named("model.clutter_region"))?;
        let sensor = Sensor::new(SensorId(0), measurement, m.p_d, clutter)?;
        let birth = m
            .birth
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let g = Gaussian::new(SVector::<f64, S>::from_fn(|i, _| b.m[i]), mat(&b.P))
                    .map_err(|e| Error::from(e.at(format!("model.birth[{i}].P"))))?;
                Ok((b.w, g))
            })
            .collect::<Result<Vec<_>>>()?;
        let from_measurements = match &m.birth_from_measurements {
            Some(b) => {
                let cov = Gaussian::new(SVector::<f64, S>::zeros(), mat(&b.P))
                    .map_err(|e| Error::from(e.at("model.birth_from_measurements.P")))?;
                let pinv = h.transpose()
                    * (h * h.transpose()).try_inverse().ok_or_else(|| {
                        scenario("model.birth_from_measurements", "H H^T is singular: no state maps onto a measurement")
                    })?;
                let p = *cov.cov();
                Some(MeasurementBirth::new(b.w, b.threshold, move |z: &SVector<f64, M>| {
                    Gaussian::new(pinv * z, p).unwrap_or(cov)
                })?)
            }
            None => None,
        };
        let params = params.measurement_driven_birth(params.measurement_driven_birth || from_measurements.is_some());
        let mut filter = GmPhd::new(params.check()?, motion, birth)?;
        let zs: Vec<Vec<SVector<f64, M>>> = self
            .steps
            .iter()
            .map(|s| s.measurements.iter().map(|z| SVector::from_fn(|i, _| z.z[i])).collect())
            .collect();
        let start = Instant::now();
        let mut estimates = Vec::with_capacity(self.steps.len());
        for (s, z) in self.steps.iter().zip(&zs) {
            filter.predict_to(s.t)?;
            let report = filter.update(&sensor, z)?;
            filter.reduce();
            estimates.push(filter.extract());
            if let Some(b) = &from_measurements {
                filter.add_births(b.propose(&report, z))?;
            }
        }
        let seconds_per_step = start.elapsed().as_secs_f64() / self.steps.len().max(1) as f64;
        let pos = m.ospa.as_ref().map(|o| o.position_idx.clone()).unwrap_or_else(|| (0..S).collect());
        let project = |x: &[f64]| -> SVector<f64, 3> {
            let mut v = SVector::<f64, 3>::zeros();
            for (k, &i) in pos.iter().take(3).enumerate() {
                v[k] = x[i];
            }
            v
        };
        let mut labels = std::collections::BTreeSet::new();
        let mut steps = Vec::with_capacity(self.steps.len());
        let (mut sum_o, mut sum_g, mut n_scored) = (0.0, 0.0, 0usize);
        for (k, (s, est)) in self.steps.iter().zip(&estimates).enumerate() {
            labels.extend(est.iter().map(|e| e.label));
            let (o, g) = match (&s.truth, &m.ospa) {
                (Some(truth), Some(spec)) => {
                    let x: Vec<_> = truth.iter().map(|t| project(&t.x)).collect();
                    let y: Vec<_> = est.iter().map(|e| project(e.mean.as_slice())).collect();
                    let o = ospa(&x, &y, spec.c, spec.p)?.total;
                    let g = gospa(&x, &y, spec.c, spec.p)?.total;
                    sum_o += o;
                    sum_g += g;
                    n_scored += 1;
                    (Some(o), Some(g))
                }
                _ => (None, None),
            };
            steps.push(TrackStep {
                k: s.k.unwrap_or(k as u64 + 1),
                t: s.t,
                estimates: est
                    .iter()
                    .map(|e| EstimateOut {
                        label: e.label.0,
                        track: e.track,
                        x: e.mean.iter().copied().collect(),
                        w: e.weight,
                        confirmed: e.confirmed,
                        coasting: e.coasting,
                    })
                    .collect(),
                ospa: o,
                gospa: g,
            });
        }
        let mean = |s: f64| (n_scored > 0).then(|| s / n_scored as f64);
        let mot = match &m.ospa {
            Some(spec) if self.steps.iter().all(|s| s.truth.is_some()) && !self.steps.is_empty() => {
                let zero = m.mot.as_ref().map_or(spec.c, |t| t.zero_distance);
                let truth: Vec<Vec<TrackPoint<3>>> = self
                    .steps
                    .iter()
                    .map(|s| s.truth.iter().flatten().map(|t| TrackPoint { id: t.id, x: project(&t.x) }).collect())
                    .collect();
                let tracks: Vec<Vec<TrackPoint<3>>> = estimates
                    .iter()
                    .map(|est| {
                        est.iter().map(|e| TrackPoint { id: e.label.0, x: project(e.mean.as_slice()) }).collect()
                    })
                    .collect();
                let seq = MotSequence::points(&truth, &tracks, zero)?;
                Some(MotSummary::of(&MotScores::of(&seq), zero))
            }
            _ => None,
        };
        Ok(TrackOutput {
            steps,
            summary: TrackSummary {
                ospa_mean: mean(sum_o),
                gospa_mean: mean(sum_g),
                labels: labels.len(),
                mot,
                seconds_per_step,
            },
        })
    }
}
