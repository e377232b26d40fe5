//! The operating modes a strategy reports (`#ev`, `#charge`, …).

/// The fixed vocabulary of operating modes, so that summaries are comparable
/// across strategies. In `.ems` they are written `#ev`, `#charge`, ...
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Mode {
    #[default]
    Standstill = 0,
    Ev = 1,
    EngineStart = 2,
    EngineOnly = 3,
    Charge = 4,
    Boost = 5,
    Regen = 6,
    Sailing = 7,
    EngineStop = 8,
    Brake = 9,
}

impl Mode {
    pub const ALL: [Mode; 10] = [
        Mode::Standstill,
        Mode::Ev,
        Mode::EngineStart,
        Mode::EngineOnly,
        Mode::Charge,
        Mode::Boost,
        Mode::Regen,
        Mode::Sailing,
        Mode::EngineStop,
        Mode::Brake,
    ];

    /// Name used in `.ems` (`#ev`), traces and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Standstill => "standstill",
            Mode::Ev => "ev",
            Mode::EngineStart => "engine_start",
            Mode::EngineOnly => "engine_only",
            Mode::Charge => "charge",
            Mode::Boost => "boost",
            Mode::Regen => "regen",
            Mode::Sailing => "sailing",
            Mode::EngineStop => "engine_stop",
            Mode::Brake => "brake",
        }
    }

    pub fn from_name(s: &str) -> Option<Mode> {
        Mode::ALL.iter().copied().find(|m| m.name() == s)
    }

    /// Decode the VM's slot value; anything that is not an exact code is `None`.
    pub fn from_code(x: f64) -> Option<Mode> {
        // `as` saturates (NaN to 0), so only an exact code converts back to
        // itself; no `fract` (a libm call on the per-step path).
        let i = x as usize;
        match Mode::ALL.get(i) {
            Some(m) if i as f64 == x => Some(*m),
            _ => None,
        }
    }
}
