//! Powertrain architectures: what a vehicle file declares and what a
//! strategy's `for` clause targets.

use serde::Deserialize;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    P0,
    P2,
    /// An engine through the gearbox on one axle, an e-axle on the other.
    P4,
    P0p2,
    P0p4,
    /// P2 on the gearbox input and a P4 e-axle on the other axle.
    P2p4,
    P0p2p4,
    /// A machine on the gearbox output (P3), behind a shifting gearbox: it
    /// drives the wheels through the final drive alone, also during a shift.
    P3,
    P0p3,
    P2p3,
    P0p2p3,
    P3p4,
    P0p3p4,
    P2p3p4,
    P0p2p3p4,
    /// Series: engine and generator (`p0` on the crank) with no mechanical
    /// path to the wheels; a traction machine (`p2`) behind a single-speed reduction.
    Series,
    /// A series powertrain with a P4 e-axle on the other axle.
    SeriesP4,
    /// Power split: engine, MG1 (`p0`) and the output joined by a planetary
    /// gear set; MG2 (`p2`) on the output; a fixed reduction to the wheels.
    PowerSplit,
    /// A power split with a P4 e-axle on the other axle (Toyota E-Four).
    PowerSplitP4,
    Bev,
    /// Dual-motor battery-electric: `p2` on the gearbox's axle, `p4` on the other.
    BevP4,
    Conventional,
}

impl Architecture {
    pub const ALL: [Architecture; 22] = [
        Architecture::P0,
        Architecture::P2,
        Architecture::P4,
        Architecture::P0p2,
        Architecture::P0p4,
        Architecture::P2p4,
        Architecture::P0p2p4,
        Architecture::P3,
        Architecture::P0p3,
        Architecture::P2p3,
        Architecture::P0p2p3,
        Architecture::P3p4,
        Architecture::P0p3p4,
        Architecture::P2p3p4,
        Architecture::P0p2p3p4,
        Architecture::Series,
        Architecture::SeriesP4,
        Architecture::PowerSplit,
        Architecture::PowerSplitP4,
        Architecture::Bev,
        Architecture::BevP4,
        Architecture::Conventional,
    ];

    /// The name in vehicle files and `strategy x for NAME;`.
    pub fn name(self) -> &'static str {
        match self {
            Architecture::P0 => "p0",
            Architecture::P2 => "p2",
            Architecture::P4 => "p4",
            Architecture::P0p2 => "p0p2",
            Architecture::P0p4 => "p0p4",
            Architecture::P2p4 => "p2p4",
            Architecture::P0p2p4 => "p0p2p4",
            Architecture::P3 => "p3",
            Architecture::P0p3 => "p0p3",
            Architecture::P2p3 => "p2p3",
            Architecture::P0p2p3 => "p0p2p3",
            Architecture::P3p4 => "p3p4",
            Architecture::P0p3p4 => "p0p3p4",
            Architecture::P2p3p4 => "p2p3p4",
            Architecture::P0p2p3p4 => "p0p2p3p4",
            Architecture::Series => "series",
            Architecture::SeriesP4 => "series_p4",
            Architecture::PowerSplit => "power_split",
            Architecture::PowerSplitP4 => "power_split_p4",
            Architecture::Bev => "bev",
            Architecture::BevP4 => "bev_p4",
            Architecture::Conventional => "conventional",
        }
    }

    pub fn from_name(s: &str) -> Option<Architecture> {
        Architecture::ALL.into_iter().find(|a| a.name() == s)
    }
}

impl std::fmt::Display for Architecture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
