//! What the final gather does ([`FinalGatherMode`]), how hard it works ([`GatherOptions`]) and
//! what it reports ([`GatherStats`]).

use crate::error::{Error, Result};
use serde::Serialize;

/// Which part of the irradiance the final gather recomputes at the output points
/// (`--final-gather`, `docs/MATH.md` "Final gather").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FinalGatherMode {
    /// None: the outputs read the irradiance map.
    #[default]
    Off,
    /// The direct light exactly, the map's indirect part for the rest (a map solved with
    /// `SolveOptions::direct_part`).
    Direct,
    /// The direct light exactly plus one bounce gathered from the map's radiosity.
    Full,
}

impl std::str::FromStr for FinalGatherMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "off" => Ok(FinalGatherMode::Off),
            "direct" => Ok(FinalGatherMode::Direct),
            "full" => Ok(FinalGatherMode::Full),
            _ => Err(format!("unknown final gather '{s}' (off, direct, full)")),
        }
    }
}

impl FinalGatherMode {
    /// The command-line name: `off`, `direct` or `full`.
    pub fn as_str(self) -> &'static str {
        match self {
            FinalGatherMode::Off => "off",
            FinalGatherMode::Direct => "direct",
            FinalGatherMode::Full => "full",
        }
    }
}

impl std::fmt::Display for FinalGatherMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The stratified rounds of shadow rays towards one emitter triangle from one point: each
/// a square number of strata (4 × 4, 8 × 8, …); a point starts at the round whose strata
/// are small enough for the triangle's form factor ([`SHADOW_STRATUM_FACTOR`]) and adds
/// the next while its penumbra's stated error is above its share of the target.
pub const SHADOW_ROUNDS: [u64; 4] = [16, 64, 256, 1024];
/// The largest form factor one shadow-ray stratum may cover in a point's first round: a
/// large emitter gets more strata at once, so that a small occluder is not missed.
pub const SHADOW_STRATUM_FACTOR: f64 = 0.05 / 16.0;
/// Rays of one stratified round of the indirect gather (4 × 4 strata of the cosine
/// distribution; a point starts with two rounds).
pub const GATHER_ROUND: u64 = 16;
/// The sizes of the indirect gather's later rounds (4 × 4, 8 × 8, 16 × 16 strata): each round
/// the largest of them no bigger than the rays taken so far ([`next_gather_round`]), so that
/// a point which needs many rays gets them in finer strata.
pub const GATHER_ROUNDS: [u64; 3] = [16, 64, 256];

/// The next indirect round after `taken` rays under the cap `max` (the most rays): the
/// largest of [`GATHER_ROUNDS`] no bigger than `taken` that fits under `max`, if any.
/// From two rounds of 16 it goes 16, 16 (64 rays), 64, 64, 64 (256), 256, 256, 256 (1 024).
pub fn next_gather_round(taken: u64, max: u64) -> Option<u64> {
    GATHER_ROUNDS
        .iter()
        .rev()
        .copied()
        .find(|&size| size <= taken.max(GATHER_ROUND) && taken + size <= max)
}

/// How the final gather spends its rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatherOptions {
    /// What it recomputes.
    pub mode: FinalGatherMode,
    /// The target relative standard error of a point's gathered irradiance (mean over the
    /// channels): rays are added until the stated error is below it, or a cap is reached.
    pub target_error: f64,
    /// Most indirect rays per point.
    pub max_gather_rays: u64,
    /// Bounces traced before a gather ray reads the map (1: the map is read where the
    /// first ray lands; 2: one more bounce is traced from there first).
    pub bounces: u32,
    /// The irradiance cache's accuracy a (Ward's): the indirect part is computed at some
    /// points and interpolated at those within a R_i of one (R_i its rays' harmonic mean
    /// distance); 0 computes it at every point.
    pub cache: f64,

    /// The run seed; each point derives its own from it (the same result for any thread
    /// count).
    pub seed: u64,
}

impl GatherOptions {
    /// The defaults: 2% relative standard error, at most 1 024 indirect rays per point, the
    /// map read after one bounce, the irradiance cache at a = 0.2.
    pub const DEFAULT: GatherOptions = GatherOptions {
        mode: FinalGatherMode::Off,
        target_error: 0.02,
        max_gather_rays: 1024,
        bounces: 1,
        cache: 0.2,
        seed: 0x00F1_6A7E_5EED,
    };

    /// Fails on a target error that is not a positive finite number, or no indirect rays.
    pub fn check(&self) -> Result<()> {
        if !(self.target_error > 0.0 && self.target_error.is_finite()) {
            return Err(Error::setting(
                "gather-error",
                "must be a positive finite number",
            ));
        }
        if !(self.cache >= 0.0 && self.cache <= 1.0) {
            return Err(Error::setting(
                "gather-cache",
                "must be in [0, 1] (0: no cache)",
            ));
        }
        if !(1..=8).contains(&self.bounces) {
            return Err(Error::setting("gather-bounces", "must be 1 to 8"));
        }
        if self.max_gather_rays < 2 * GATHER_ROUND {
            return Err(Error::setting(
                "gather-max-rays",
                format!("must be at least {}", 2 * GATHER_ROUND),
            ));
        }
        Ok(())
    }
}

impl Default for GatherOptions {
    fn default() -> Self {
        GatherOptions::DEFAULT
    }
}

/// What a final gather did (the `final_gather` object of the stats, `docs/CLI.md`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GatherStats {
    /// `direct` or `full`.
    pub mode: String,
    /// Output points gathered.
    pub points: u64,
    /// Points whose indirect part was computed (the irradiance cache's records; all points
    /// without the cache).
    pub records: u64,
    /// Seconds the gather took.
    pub seconds: f64,
    /// Shadow rays towards the emitters.
    pub shadow_rays: u64,
    /// Indirect rays (one bounce into the map).
    pub gather_rays: u64,
    /// The mean over points of the stated relative standard error (channel means).
    pub mean_relative_std_error: f64,
    /// The largest stated relative standard error of a point.
    pub max_relative_std_error: f64,
    /// Points that reached a ray cap before their target error.
    pub points_at_cap: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_grow_with_the_rays_taken_and_fill_the_cap() {
        let mut taken = 2 * GATHER_ROUND;
        let mut sizes = Vec::new();
        while let Some(size) = next_gather_round(taken, 1024) {
            sizes.push(size);
            taken += size;
        }
        assert_eq!(sizes, [16, 16, 64, 64, 64, 256, 256, 256]);
        assert_eq!(taken, 1024);
        // Under a cap that is no sum of them, the smaller rounds fill what is left.
        let mut taken = 2 * GATHER_ROUND;
        while let Some(size) = next_gather_round(taken, 500) {
            taken += size;
        }
        assert_eq!(taken, 496);
    }
}
