//! Four legs at the corners of the body, for kinematics and drawing.

use nalgebra::{Point3, Vector3};

use crate::{BodyParams, LegModel};

/// Where a leg is mounted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LegCorner {
    /// Front left: hip at (+l/2, +w/2).
    FrontLeft,
    /// Front right: hip at (+l/2, −w/2).
    FrontRight,
    /// Hind left: hip at (−l/2, +w/2).
    HindLeft,
    /// Hind right: hip at (−l/2, −w/2).
    HindRight,
}

impl LegCorner {
    /// All four, in the order FL, FR, HL, HR.
    pub const ALL: [LegCorner; 4] = [
        LegCorner::FrontLeft,
        LegCorner::FrontRight,
        LegCorner::HindLeft,
        LegCorner::HindRight,
    ];

    /// Short name: "fl", "fr", "hl", "hr".
    pub fn short_name(self) -> &'static str {
        match self {
            Self::FrontLeft => "fl",
            Self::FrontRight => "fr",
            Self::HindLeft => "hl",
            Self::HindRight => "hr",
        }
    }

    /// +1 for a left leg, −1 for a right one.
    pub fn side(self) -> f64 {
        match self {
            Self::FrontLeft | Self::HindLeft => 1.0,
            Self::FrontRight | Self::HindRight => -1.0,
        }
    }

    fn front(self) -> f64 {
        match self {
            Self::FrontLeft | Self::FrontRight => 1.0,
            Self::HindLeft | Self::HindRight => -1.0,
        }
    }
}

/// The body with a leg at each corner.
///
/// A leg's base frame is its hip (the side-swing joint) translated to the corner. The leg model
/// describes a left leg (link d along +y); a right leg is its mirror image in the body's x-z
/// plane, so its link d points along −y, away from the body, and a positive side-swing angle
/// moves both feet the same way relative to their own side (outwards for a positive angle).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quadruped {
    /// Body dimensions.
    pub body: BodyParams,
}

impl Quadruped {
    /// A quadruped with the given body.
    pub fn new(body: BodyParams) -> Self {
        Self { body }
    }

    /// The hip (side-swing joint) of a leg in the body frame, m: (±l/2, ±w/2, 0).
    pub fn body_from_hip(&self, corner: LegCorner) -> Vector3<f64> {
        Vector3::new(
            corner.front() * 0.5 * self.body.length_m,
            corner.side() * 0.5 * self.body.width_m,
            0.0,
        )
    }

    /// A point given in a leg's base frame, in the body frame.
    pub fn to_body(&self, corner: LegCorner, p_leg: &Point3<f64>) -> Point3<f64> {
        let mirrored = Point3::new(p_leg.x, corner.side() * p_leg.y, p_leg.z);
        mirrored + self.body_from_hip(corner)
    }

    /// O1–O4 of a leg at `q_rad`, in the body frame, m.
    pub fn link_ends_in_body<M: LegModel>(
        &self,
        model: &M,
        corner: LegCorner,
        q_rad: &Vector3<f64>,
    ) -> [Point3<f64>; 4] {
        model.link_ends(q_rad).map(|p| self.to_body(corner, &p))
    }
}
