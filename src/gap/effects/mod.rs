//! The catalogue of candidate unmodelled effects. Each is a small parametric
//! extension of the model (its `apply` sets [`RunEffects`]) with a
//! *signature*: the change of the compared channels per unit of each
//! parameter, linearised around the current replay, which is what the fit
//! and the selection use (`fit.rs`, `select.rs`). Effects with different
//! signatures (a constant offset at standstill, a loss ∝ I², a fuel excess
//! decaying with coolant temperature, …) are told apart by it.

mod aux_load;
mod battery_power_limit;
mod battery_temperature;
mod cold_start;
mod drivetrain_loss;
mod engine_efficiency;
mod engine_start_penalty;
mod grade;
mod hvac_load;
mod mass;
mod regen_limit;
mod road_load;
mod signal_delay;
mod soc_bias;

use super::columns::Channel;
use super::import::Run;
use super::replay::{RunEffects, Sim};

/// Global parameters are shared by all runs (cross-validated by run);
/// per-run ones are fitted on alternate time blocks of each run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    Global,
    PerRun,
}

/// What a signature needs: the run, its replay and the marginal response of
/// the primary channels to wheel power.
pub struct Ctx<'a> {
    pub run: &'a Run,
    pub sim: &'a Sim,
    /// d(battery power)/d(wheel power) in traction and in braking.
    pub bp_pos: f64,
    pub bp_neg: f64,
    /// d(fuel rate)/d(wheel power) in traction, g/J.
    pub fuel_pos: f64,
}

impl Ctx<'_> {
    /// Response of the primary channels to an extra road force `df[k]` (N).
    pub fn road_force(&self, df: &[f64]) -> Vec<(Channel, Vec<f64>)> {
        let s = self.sim;
        let mut out = Vec::new();
        if s.ch.contains_key(&Channel::BatteryPower) {
            out.push((
                Channel::BatteryPower,
                (0..df.len())
                    .map(|k| df[k] * s.v[k] * if s.wheel_w[k] >= 0.0 { self.bp_pos } else { self.bp_neg })
                    .collect(),
            ));
        }
        if s.ch.contains_key(&Channel::FuelRate) {
            out.push((
                Channel::FuelRate,
                (0..df.len())
                    .map(|k| {
                        if s.wheel_w[k] >= 0.0 {
                            df[k] * s.v[k] * self.fuel_pos
                        } else {
                            0.0
                        }
                    })
                    .collect(),
            ));
        }
        out
    }

    /// Response of the primary channels to the extra road force `df[k]` (N)
    /// taken whole: the secant g(w + df·v) − g(w) of the piecewise-linear
    /// response g (traction / braking slopes), not the tangent at w. A large
    /// force (a hill) turns traction into braking, where less comes back.
    pub fn road_force_secant(&self, df: &[f64]) -> Vec<(Channel, Vec<f64>)> {
        let s = self.sim;
        let bat = |w: f64| if w >= 0.0 { self.bp_pos * w } else { self.bp_neg * w };
        let fuel = |w: f64| w.max(0.0) * self.fuel_pos;
        let mut out = Vec::new();
        let col = |g: &dyn Fn(f64) -> f64| -> Vec<f64> {
            (0..df.len())
                .map(|k| {
                    let w = s.wheel_w[k];
                    g(w + df[k] * s.v[k]) - g(w)
                })
                .collect()
        };
        if s.ch.contains_key(&Channel::BatteryPower) {
            out.push((Channel::BatteryPower, col(&bat)));
        }
        if s.ch.contains_key(&Channel::FuelRate) {
            out.push((Channel::FuelRate, col(&fuel)));
        }
        out
    }
}

/// One signature: per channel, one column per parameter.
pub type Signature = Vec<(Channel, Vec<Vec<f64>>)>;

/// The identity of a catalogue effect; its name is what users write
/// (`--effects cold_start,aux_load`) and what reports show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EffectId {
    AuxLoad,
    HvacLoad,
    BatteryTemperature,
    ColdStart,
    RoadLoad,
    Mass,
    Grade,
    DrivetrainLoss,
    RegenLimit,
    EngineStartPenalty,
    SocBias,
    SignalDelay,
    EngineEfficiency,
    BatteryPowerLimit,
}

impl EffectId {
    pub const ALL: [EffectId; 14] = [
        EffectId::AuxLoad,
        EffectId::HvacLoad,
        EffectId::BatteryTemperature,
        EffectId::ColdStart,
        EffectId::RoadLoad,
        EffectId::Mass,
        EffectId::Grade,
        EffectId::DrivetrainLoss,
        EffectId::RegenLimit,
        EffectId::EngineStartPenalty,
        EffectId::SocBias,
        EffectId::SignalDelay,
        EffectId::EngineEfficiency,
        EffectId::BatteryPowerLimit,
    ];

    /// The fixed name (`aux_load`, …).
    pub fn name(self) -> &'static str {
        match self {
            EffectId::AuxLoad => "aux_load",
            EffectId::HvacLoad => "hvac_load",
            EffectId::BatteryTemperature => "battery_temperature",
            EffectId::ColdStart => "cold_start",
            EffectId::RoadLoad => "road_load",
            EffectId::Mass => "mass",
            EffectId::Grade => "grade",
            EffectId::DrivetrainLoss => "drivetrain_loss",
            EffectId::RegenLimit => "regen_limit",
            EffectId::EngineStartPenalty => "engine_start_penalty",
            EffectId::SocBias => "soc_bias",
            EffectId::SignalDelay => "signal_delay",
            EffectId::EngineEfficiency => "engine_efficiency",
            EffectId::BatteryPowerLimit => "battery_power_limit",
        }
    }

    pub fn from_name(s: &str) -> Option<EffectId> {
        EffectId::ALL.into_iter().find(|e| e.name() == s)
    }
}

impl std::fmt::Display for EffectId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

pub trait Effect: Sync {
    fn id(&self) -> EffectId;
    /// The fixed name (`aux_load`, …).
    fn name(&self) -> &'static str {
        self.id().name()
    }
    fn scope(&self) -> Scope;
    /// A parameter of the base calibration only, never a candidate effect.
    fn base_only(&self) -> bool {
        false
    }
    /// Whether the effect moves little or none of the logged energy by
    /// construction — a delay of the logged signals, an offset of the SOC
    /// reading, the pack's resistance (which shows in its voltage and
    /// current, not in its terminal power): it can only earn its place by
    /// the residual it removes. Every other effect must also cut the energy gap.
    fn energy_neutral(&self) -> bool {
        false
    }
    /// Whether the battery-power change of the signature is a real change of
    /// the pack current, which moves the voltage too (R·ΔI; derived for the
    /// fit when the signature gives no voltage column). Not so for a delay
    /// of the logged channels.
    fn moves_voltage(&self) -> bool {
        true
    }
    /// Parameter names, with units.
    fn params(&self) -> &'static [&'static str];
    /// Whether the run has what the effect needs (channels, components).
    fn available(&self, run: &Run, sim: &Sim) -> bool;
    fn signature(&self, cx: &Ctx<'_>) -> Signature;
    /// Add the effect with parameters `p` to `fx`.
    fn apply(&self, p: &[f64], run: &Run, fx: &mut RunEffects);
    /// The effect's quantity for one run (e.g. the mean extra load, W).
    fn value(&self, p: &[f64], run: &Run, sim: &Sim) -> f64;
    /// Unit of [`Effect::value`].
    fn value_unit(&self) -> &'static str;
    /// Further quantities of the effect for one run, each named with its
    /// unit (a second limit, …); none by default.
    fn more_values(&self, _p: &[f64], _run: &Run, _sim: &Sim) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// Time scale of the signature, s: residuals are compared as means over
    /// windows of this length (by default the 60 s blocks: the scale of the
    /// energy error; sample-scale effects override it).
    fn window_s(&self) -> f64 {
        60.0
    }
    /// Effects whose response is far from linear and shaped by the
    /// strategy's own reaction (a lower battery limit that keeps the engine
    /// running) are fitted on a closed-loop signature instead: per
    /// parameter, the change of the compared channels when the run is
    /// replayed with the parameter moved by this step from the replay's
    /// value (`sim.effects`), for the selection. Such an effect is refined
    /// by its [`Effect::grid`] search, not re-linearised. `None` (the
    /// default): the analytic [`Effect::signature`].
    fn probe_steps(&self, _sim: &Sim) -> Option<Vec<f64>> {
        None
    }
    /// Effects whose closed-loop response has steps (a limit that flips the
    /// strategy's decisions) are refined by a search over these candidate
    /// values per parameter (closed-loop re-runs, one coordinate at a time),
    /// not by Gauss-Newton; `None` (the default): Gauss-Newton.
    fn grid(&self) -> Option<Vec<Vec<f64>>> {
        None
    }
    /// Physical bounds of the parameters (the fit clamps to them).
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.params()
            .iter()
            .map(|_| (f64::NEG_INFINITY, f64::INFINITY))
            .collect()
    }
    /// The range of the parameters as a base calibration (nominal tests of a
    /// healthy car), documented in `docs/gap.md`; by default [`Effect::bounds`].
    fn base_bounds(&self) -> Vec<(f64, f64)> {
        self.bounds()
    }
}

/// Every effect, in a fixed order.
pub fn catalogue() -> Vec<Box<dyn Effect>> {
    vec![
        Box::new(aux_load::AuxLoad),
        Box::new(hvac_load::HvacLoad),
        Box::new(battery_temperature::BatteryTemperature),
        Box::new(cold_start::ColdStart),
        Box::new(road_load::RoadLoad),
        Box::new(mass::Mass),
        Box::new(grade::Grade),
        Box::new(drivetrain_loss::DrivetrainLoss),
        Box::new(regen_limit::RegenLimit),
        Box::new(engine_start_penalty::EngineStartPenalty),
        Box::new(soc_bias::SocBias),
        Box::new(signal_delay::SignalDelay),
        Box::new(engine_efficiency::EngineEfficiency),
        Box::new(battery_power_limit::BatteryPowerLimit),
    ]
}

/// The names of the candidate effects (the catalogue without the
/// base-calibration-only parameters).
/// The effects `emsc gap` may name (the base-only ones are calibrated, not named).
pub fn selectable() -> Vec<EffectId> {
    catalogue().iter().filter(|e| !e.base_only()).map(|e| e.id()).collect()
}

/// Their names.
pub fn names() -> Vec<&'static str> {
    selectable().into_iter().map(EffectId::name).collect()
}

pub(crate) fn has_battery(run: &Run, sim: &Sim) -> bool {
    run.has(Channel::BatteryPower) && sim.ch.contains_key(&Channel::BatteryPower)
}

pub(crate) fn has_fuel(run: &Run, sim: &Sim) -> bool {
    (run.has(Channel::FuelRate) || run.has(Channel::Co2Rate)) && sim.ch.contains_key(&Channel::FuelRate)
}

pub(crate) fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}
