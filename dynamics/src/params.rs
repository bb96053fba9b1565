//! Table I of the Mini-Bot paper as typed parameters, in SI units.

use std::fmt;
use std::str::FromStr;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

/// The gravity with which the paper's printed results (Table IV) come out of its own model.
///
/// The paper gives lengths in centimetres and its Table IV is reproduced only with lengths in
/// metres and g = 0.98 m/s²: the paper's length and gravity units disagree by a factor of ten.
/// See `docs/model.md`.
pub const PAPER_GRAVITY_M_S2: f64 = 0.98;

/// Geometry and mass of one leg (Table I), links modelled as uniform rods.
///
/// Link 1 is the side-swing hip (abduction) link of length `d_m`, link 2 the thigh (`l2_m`),
/// link 3 the shank (`l3_m`). Each rod has its centre of mass at mid-length and inertia
/// `m·L²/12` about its centre, about any axis normal to the rod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegParams {
    /// Length of the side-swing hip link d. Default 0.071 m.
    pub d_m: f64,
    /// Length of the thigh L2. Default 0.123 m.
    pub l2_m: f64,
    /// Length of the shank L3. Default 0.165 m.
    pub l3_m: f64,
    /// Mass of the side-swing hip link. Default 0.748 kg.
    pub m1_kg: f64,
    /// Mass of the thigh. Default 0.360 kg.
    pub m2_kg: f64,
    /// Mass of the shank. Default 0.072 kg.
    pub m3_kg: f64,
    /// Magnitude of gravity. 9.81 m/s² (`si`) or 0.98 m/s² (`paper`).
    pub gravity_m_s2: f64,
}

impl LegParams {
    /// Table I with standard gravity: the physical leg.
    pub fn si() -> Self {
        Self {
            d_m: 0.071,
            l2_m: 0.123,
            l3_m: 0.165,
            m1_kg: 0.748,
            m2_kg: 0.360,
            m3_kg: 0.072,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
        }
    }

    /// Table I with g = 0.98 m/s², the value that reproduces the paper's Table IV.
    pub fn paper() -> Self {
        Self {
            gravity_m_s2: PAPER_GRAVITY_M_S2,
            ..Self::si()
        }
    }

    /// The parameters of a named preset.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Paper => Self::paper(),
            Preset::Si => Self::si(),
        }
    }

    /// Link lengths `[d, L2, L3]`, m.
    pub fn lengths_m(&self) -> [f64; 3] {
        [self.d_m, self.l2_m, self.l3_m]
    }

    /// Link masses `[m1, m2, m3]`, kg.
    pub fn masses_kg(&self) -> [f64; 3] {
        [self.m1_kg, self.m2_kg, self.m3_kg]
    }

    /// Rod inertia of each link about its centre of mass, `m·L²/12`, kg·m² (the paper's eq. 7).
    pub fn rod_inertias_kg_m2(&self) -> [f64; 3] {
        let l = self.lengths_m();
        let m = self.masses_kg();
        [0, 1, 2].map(|i| m[i] * l[i] * l[i] / 12.0)
    }
}

impl Default for LegParams {
    fn default() -> Self {
        Self::si()
    }
}

/// A named parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// Table I with g = 0.98 m/s²: reproduces the paper's Table IV.
    Paper,
    /// Table I with g = 9.81 m/s²: the physical leg.
    #[default]
    Si,
}

impl FromStr for Preset {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(Self::Paper),
            "si" => Ok(Self::Si),
            other => Err(UnknownName {
                what: "preset",
                name: other.to_owned(),
                expected: "paper, si",
            }),
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Paper => "paper",
            Self::Si => "si",
        })
    }
}

/// A name that is not one of the accepted ones.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownName {
    /// What was being named, e.g. "preset".
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The accepted names, comma separated.
    pub expected: &'static str,
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} `{}` (expected one of: {})",
            self.what, self.name, self.expected
        )
    }
}

impl std::error::Error for UnknownName {}

/// The Mini-Bot body (Table I), for placing the four legs at its corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyParams {
    /// Body length l along x (forward). Default 0.36 m.
    pub length_m: f64,
    /// Body width w along y (left). Default 0.166 m.
    pub width_m: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        Self {
            length_m: 0.36,
            width_m: 0.166,
        }
    }
}
