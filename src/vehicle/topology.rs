//! The powertrain as a composition: which shaft each part sits on and how the
//! engine's side reaches the gearbox (docs/vehicle.md, section 2).
//!
//! The vehicle file writes it as a `topology` section; the component sections
//! (`engine`, `p0`, `p2`, `p3`, `p4`, `planetary`) give each part's data. The plant
//! is one formulation over these seats (docs/physics.md): a part that is
//! absent contributes nothing, so any valid composition runs through the same
//! step. The architecture name a strategy's `for` clause targets is derived
//! from the composition, never declared beside it unchecked.

use serde::Deserialize;

use super::spec::VehicleSpec;
use super::validate::Issue;
use crate::hcu::Architecture;

/// A part the topology places.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PartSpec {
    Engine,
    P0,
    P2,
    P3,
    P4,
}

impl PartSpec {
    pub fn name(self) -> &'static str {
        match self {
            PartSpec::Engine => "engine",
            PartSpec::P0 => "p0",
            PartSpec::P2 => "p2",
            PartSpec::P3 => "p3",
            PartSpec::P4 => "p4",
        }
    }
}

/// How the crankshaft reaches the gearbox input.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CouplingSpec {
    /// A clutch: K0 of a parallel hybrid, or a conventional car's launch
    /// clutch or torque converter (`transmission.kind` says which).
    Clutch,
    /// A planetary gear set: engine on the carrier, the `sun` machine on the
    /// sun, the gearbox input (a fixed reduction) on the ring.
    Planetary,
    /// No mechanical path: the engine only turns its generator (series).
    None,
}

/// The `topology` section: the seats, each a list of the parts on it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TopologySpec {
    /// The crankshaft: `engine`, and `p0` (a belt machine, or at
    /// `belt_ratio: 1.0` one on the crank itself, P1).
    #[serde(default)]
    pub crank: Vec<PartSpec>,
    /// The crankshaft's path to the gearbox input.
    pub engine_to_gearbox: CouplingSpec,
    /// A power split's sun gear: `p0` (MG1).
    #[serde(default)]
    pub sun: Vec<PartSpec>,
    /// The gearbox input shaft (a power split's ring, the reduction's input): `p2`.
    #[serde(default)]
    pub gearbox_input: Vec<PartSpec>,
    /// The gearbox output shaft, ahead of the final drive: `p3`.
    #[serde(default)]
    pub gearbox_output: Vec<PartSpec>,
    /// The axle the gearbox does not drive: `p4`, an e-axle.
    #[serde(default)]
    pub other_axle: Vec<PartSpec>,
}

/// Where a crank-side machine sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum P0Seat {
    Crank,
    Sun,
}

/// A resolved composition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topology {
    pub engine: bool,
    pub p0: Option<P0Seat>,
    pub coupling: CouplingSpec,
    pub p2: bool,
    pub p3: bool,
    pub p4: bool,
}

impl TopologySpec {
    /// The seats as written; what is misplaced or doubled is the checks' to
    /// report, this only reads where each part is.
    pub fn resolve(&self) -> Topology {
        let on = |seat: &[PartSpec], p: PartSpec| seat.contains(&p);
        Topology {
            engine: on(&self.crank, PartSpec::Engine),
            p0: if on(&self.sun, PartSpec::P0) {
                Some(P0Seat::Sun)
            } else if on(&self.crank, PartSpec::P0) {
                Some(P0Seat::Crank)
            } else {
                None
            },
            coupling: self.engine_to_gearbox,
            p2: on(&self.gearbox_input, PartSpec::P2),
            p3: on(&self.gearbox_output, PartSpec::P3),
            p4: on(&self.other_axle, PartSpec::P4),
        }
    }

    /// Each seat's field name, its parts as written, and the parts that can
    /// sit on it.
    pub fn seats(&self) -> [(&'static str, &[PartSpec], &'static [PartSpec]); 5] {
        [
            ("crank", &self.crank, &[PartSpec::Engine, PartSpec::P0]),
            ("sun", &self.sun, &[PartSpec::P0]),
            ("gearbox_input", &self.gearbox_input, &[PartSpec::P2]),
            ("gearbox_output", &self.gearbox_output, &[PartSpec::P3]),
            ("other_axle", &self.other_axle, &[PartSpec::P4]),
        ]
    }

    /// The section written for a composition (`describe` and the tests).
    pub fn of(t: &Topology) -> TopologySpec {
        let mut crank = Vec::new();
        if t.engine {
            crank.push(PartSpec::Engine);
        }
        if t.p0 == Some(P0Seat::Crank) {
            crank.push(PartSpec::P0);
        }
        let only = |b: bool, p: PartSpec| if b { vec![p] } else { Vec::new() };
        TopologySpec {
            crank,
            engine_to_gearbox: t.coupling,
            sun: only(t.p0 == Some(P0Seat::Sun), PartSpec::P0),
            gearbox_input: only(t.p2, PartSpec::P2),
            gearbox_output: only(t.p3, PartSpec::P3),
            other_axle: only(t.p4, PartSpec::P4),
        }
    }
}

impl Topology {
    /// The composition an architecture name stands for (a file that writes
    /// `architecture` without `topology`).
    pub fn of_architecture(a: Architecture) -> Topology {
        use Architecture::*;
        use CouplingSpec as C;
        let parallel = |p0: bool, p2: bool, p3: bool, p4: bool| Topology {
            engine: true,
            p0: p0.then_some(P0Seat::Crank),
            coupling: C::Clutch,
            p2,
            p3,
            p4,
        };
        let with = |coupling: CouplingSpec, p0: Option<P0Seat>, p4: bool| Topology {
            engine: coupling != C::None || p0.is_some(),
            p0,
            coupling,
            p2: true,
            p3: false,
            p4,
        };
        match a {
            P0 => parallel(true, false, false, false),
            P2 => parallel(false, true, false, false),
            P4 => parallel(false, false, false, true),
            P0p2 => parallel(true, true, false, false),
            P0p4 => parallel(true, false, false, true),
            P2p4 => parallel(false, true, false, true),
            P0p2p4 => parallel(true, true, false, true),
            P3 => parallel(false, false, true, false),
            P0p3 => parallel(true, false, true, false),
            P2p3 => parallel(false, true, true, false),
            P0p2p3 => parallel(true, true, true, false),
            P3p4 => parallel(false, false, true, true),
            P0p3p4 => parallel(true, false, true, true),
            P2p3p4 => parallel(false, true, true, true),
            P0p2p3p4 => parallel(true, true, true, true),
            Conventional => parallel(false, false, false, false),
            Series => with(C::None, Some(P0Seat::Crank), false),
            SeriesP4 => with(C::None, Some(P0Seat::Crank), true),
            PowerSplit => with(C::Planetary, Some(P0Seat::Sun), false),
            PowerSplitP4 => with(C::Planetary, Some(P0Seat::Sun), true),
            Bev => with(C::None, None, false),
            BevP4 => with(C::None, None, true),
        }
    }

    /// The architecture name of a composition; `None` for one that is not
    /// valid (the checks say why).
    pub fn architecture(&self) -> Option<Architecture> {
        Architecture::ALL
            .into_iter()
            .find(|a| Topology::of_architecture(*a) == *self)
    }

    /// The engine has a clutch to the gearbox (its clutch request is honoured).
    pub fn engine_clutch(&self) -> bool {
        self.engine && self.coupling == CouplingSpec::Clutch
    }

    /// The gearbox is a fixed reduction: nothing but a clutch-coupled
    /// engine needs gears here.
    pub fn single_speed(&self) -> bool {
        !self.engine_clutch()
    }

    pub fn has_machine(&self) -> bool {
        self.p0.is_some() || self.p2 || self.p3 || self.p4
    }

    /// One line of what sits where (`emsc vehicle check`).
    pub fn describe(&self) -> String {
        let ts = TopologySpec::of(self);
        let list = |v: &[PartSpec]| v.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ");
        let mut s = if ts.crank.is_empty() {
            "no crank".to_string()
        } else {
            format!("crank [{}]", list(&ts.crank))
        };
        s += match self.coupling {
            CouplingSpec::Clutch => ", clutch to the gearbox",
            CouplingSpec::Planetary => ", planetary to the gearbox",
            CouplingSpec::None => ", no path to the gearbox",
        };
        // The seats after the crank.
        for (seat, parts, _) in ts.seats().into_iter().skip(1) {
            if !parts.is_empty() {
                s += &format!(", {} [{}]", seat.replace('_', " "), list(parts));
            }
        }
        s
    }
}

/// The composition's checks, each at the field it is about: the parts are
/// on seats they can sit on, once each, and each has its section (and each
/// section a seat); the couplings have what they join; the gearbox's axle has
/// a path from a source; every machine has a battery and a battery a machine;
/// `architecture`, when written beside `topology`, names it.
pub(super) fn check(v: &VehicleSpec) -> Vec<Issue> {
    let mut out = Vec::new();
    let mut err = |path: String, message: String| out.push(Issue { path, message });
    let Some(ts) = &v.topology else {
        match v.architecture {
            // The shorthand: the components its composition needs.
            Some(a) => components(v, &Topology::of_architecture(a), &mut err),
            None => err(
                "topology".into(),
                "missing: write the powertrain's `topology: (crank: [...], engine_to_gearbox: ..., ...)` (docs/vehicle.md, section 2)"
                    .into(),
            ),
        }
        return out;
    };
    // Seats: each part where it can sit, once.
    let mut seen: Vec<(PartSpec, String)> = Vec::new();
    for (seat, parts, allowed) in ts.seats() {
        for (i, p) in parts.iter().enumerate() {
            let path = format!("topology.{seat}[{i}]");
            if let Some((_, first)) = seen.iter().find(|(q, _)| q == p) {
                err(path, format!("`{}` is already placed at `{first}`", p.name()));
                continue;
            }
            if !allowed.contains(p) {
                err(
                    path.clone(),
                    format!(
                        "`{}` cannot sit on the {}: {}",
                        p.name(),
                        seat.replace('_', " "),
                        home(*p)
                    ),
                );
            }
            seen.push((*p, path));
        }
    }
    let t = ts.resolve();
    // Couplings: what they join must be there.
    match ts.engine_to_gearbox {
        CouplingSpec::Clutch | CouplingSpec::Planetary if !t.engine => err(
            "topology.engine_to_gearbox".into(),
            "there is no `engine` on the crank to couple: write `none` for a battery-electric car".into(),
        ),
        CouplingSpec::Planetary => {
            if t.p0 != Some(P0Seat::Sun) {
                err(
                    "topology.sun".into(),
                    "a planetary coupling needs its reaction machine: write `sun: [p0]` (MG1)".into(),
                );
            }
            if v.planetary.is_none() {
                err(
                    "topology.engine_to_gearbox".into(),
                    "a planetary coupling needs a `planetary` section (tooth counts)".into(),
                );
            }
        }
        CouplingSpec::None if t.engine && t.p0 != Some(P0Seat::Crank) => err(
            "topology.crank".into(),
            "an engine with no path to the gearbox drives nothing: put its generator `p0` on the crank, or couple it (`clutch`)"
                .into(),
        ),
        _ => {}
    }
    if t.p0 == Some(P0Seat::Sun) && ts.engine_to_gearbox != CouplingSpec::Planetary {
        err(
            "topology.sun".into(),
            "there is a sun only in a planetary coupling: write `engine_to_gearbox: planetary`, or put `p0` on the crank"
                .into(),
        );
    }
    if t.p0 == Some(P0Seat::Crank) && !t.engine {
        err(
            "topology.crank".into(),
            "`p0` turns with the engine's crankshaft: there is no `engine` on it".into(),
        );
    }
    if v.planetary.is_some() && ts.engine_to_gearbox != CouplingSpec::Planetary {
        err(
            "planetary".into(),
            "a planetary gear set is used only by `engine_to_gearbox: planetary`: remove it or set None".into(),
        );
    }
    // A path to the wheels of the gearbox's axle.
    if t.p3 && !t.engine_clutch() {
        err(
            "topology.gearbox_output".into(),
            "a `p3` sits behind a shifting gearbox, which only a clutch-coupled engine has; behind a fixed reduction (series, power split, battery-electric) it is the same place as the gearbox input: write `gearbox_input: [p2]`"
                .into(),
        );
    }
    if !t.p2 && !t.p3 && !t.engine_clutch() && ts.engine_to_gearbox != CouplingSpec::Planetary {
        err(
            "topology.gearbox_input".into(),
            "nothing drives the gearbox's axle: put `p2` on the gearbox input, or couple the engine (`clutch`)".into(),
        );
    }
    if ts.engine_to_gearbox == CouplingSpec::Planetary && !t.p2 {
        err(
            "topology.gearbox_input".into(),
            "a power split here has its traction machine MG2 on the ring: write `gearbox_input: [p2]`".into(),
        );
    }
    components(v, &t, &mut err);
    if let Some(a) = v.architecture {
        match t.architecture() {
            Some(b) if a != b => err(
                "architecture".into(),
                format!("`{a}` does not name this topology, which is `{b}`: remove the line or correct it"),
            ),
            _ => {}
        }
    }
    out
}

/// The seat a part belongs on.
fn home(p: PartSpec) -> &'static str {
    match p {
        PartSpec::Engine => "the engine is on the crank",
        PartSpec::P0 => "`p0` is on the crank (belt) or on a power split's sun",
        PartSpec::P2 => "`p2` is on the gearbox input",
        PartSpec::P3 => "`p3` is on the gearbox output",
        PartSpec::P4 => "`p4` is on the other axle",
    }
}

/// Each placed part has its section, each section a seat; machines and
/// battery come together.
fn components(v: &VehicleSpec, t: &Topology, err: &mut impl FnMut(String, String)) {
    let written = v.topology.is_some();
    let place = |p: PartSpec| -> String {
        if written {
            format!("`{}`: add it to `topology`, or remove the section", p.name())
        } else {
            format!(
                "architecture `{}` has no `{}`: remove it or set None",
                v.architecture.map(|a| a.name()).unwrap_or("?"),
                p.name()
            )
        }
    };
    for (p, placed, present) in [
        (PartSpec::Engine, t.engine, v.engine.is_some()),
        (PartSpec::P0, t.p0.is_some(), v.p0.is_some()),
        (PartSpec::P2, t.p2, v.p2.is_some()),
        (PartSpec::P3, t.p3, v.p3.is_some()),
        (PartSpec::P4, t.p4, v.p4.is_some()),
    ] {
        match (placed, present) {
            (true, false) => err(
                if written {
                    seat_path(v, p)
                } else {
                    "architecture".into()
                },
                format!("`{}` is in the powertrain but has no `{}` section", p.name(), p.name()),
            ),
            (false, true) => err(p.name().into(), format!("not in the powertrain: {}", place(p))),
            _ => {}
        }
    }
    if !written && t.coupling == CouplingSpec::Planetary && v.planetary.is_none() {
        err(
            "architecture".into(),
            "a power split needs a `planetary` section".into(),
        );
    }
    if !written && t.coupling != CouplingSpec::Planetary && v.planetary.is_some() {
        err(
            "planetary".into(),
            "only a power split has a planetary gear set: remove it or set None".into(),
        );
    }
    match (t.has_machine(), v.battery.is_some()) {
        (true, false) => err(
            if written {
                "topology".into()
            } else {
                "architecture".into()
            },
            "its e-machines need a `battery`".into(),
        ),
        (false, true) => err(
            "battery".into(),
            "no e-machine uses this battery: remove it or set None".into(),
        ),
        _ => {}
    }
}

/// Where the topology places part `p` (for an error about it).
fn seat_path(v: &VehicleSpec, p: PartSpec) -> String {
    let Some(ts) = &v.topology else {
        return "topology".into();
    };
    for (seat, parts, _) in ts.seats() {
        if let Some(i) = parts.iter().position(|q| *q == p) {
            return format!("topology.{seat}[{i}]");
        }
    }
    "topology".into()
}

impl VehicleSpec {
    /// The composition: the `topology` section, else the one `architecture`
    /// names, else (a file the checks reject) what the sections present suggest.
    pub fn topology(&self) -> Topology {
        match (&self.topology, self.architecture) {
            (Some(t), _) => t.resolve(),
            (None, Some(a)) => Topology::of_architecture(a),
            (None, None) => Topology {
                engine: self.engine.is_some(),
                p0: self.p0.as_ref().map(|_| {
                    if self.planetary.is_some() {
                        P0Seat::Sun
                    } else {
                        P0Seat::Crank
                    }
                }),
                coupling: if self.planetary.is_some() {
                    CouplingSpec::Planetary
                } else if self.engine.is_some() {
                    CouplingSpec::Clutch
                } else {
                    CouplingSpec::None
                },
                p2: self.p2.is_some(),
                p3: self.p3.is_some(),
                p4: self.p4.is_some(),
            },
        }
    }

    /// The architecture name strategies target. A composition without a name
    /// is rejected by the checks; unchecked, it falls back to the declared
    /// name, else `conventional`.
    pub fn architecture(&self) -> Architecture {
        self.topology()
            .architecture()
            .or(self.architecture)
            .unwrap_or(Architecture::Conventional)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_architecture_is_one_composition_and_back() {
        for a in Architecture::ALL {
            let t = Topology::of_architecture(a);
            assert_eq!(t.architecture(), Some(a), "{a}");
            assert_eq!(TopologySpec::of(&t).resolve(), t, "{a}");
        }
    }

    #[test]
    fn an_engine_that_drives_nothing_has_no_name() {
        let t = Topology {
            engine: true,
            p0: None,
            coupling: CouplingSpec::None,
            p2: true,
            p3: false,
            p4: false,
        };
        assert_eq!(t.architecture(), None);
    }
}
