//! Four legs at the corners of the body.

use dynamics::{BodyParams, LegCorner, LegModel, LegParams, Quadruped, SpatialLeg, Vector3};

#[test]
fn hips_sit_at_the_body_corners_and_right_legs_are_mirrored() {
    let robot = Quadruped::new(BodyParams::default());
    let leg = SpatialLeg::new(LegParams::si());
    let q = Vector3::new(0.2, 0.5, -0.9);
    let hips: Vec<_> = LegCorner::ALL
        .iter()
        .map(|&c| robot.body_from_hip(c))
        .collect();
    assert_eq!(hips[0], Vector3::new(0.18, 0.083, 0.0));
    assert_eq!(hips[1], Vector3::new(0.18, -0.083, 0.0));
    assert_eq!(hips[2], Vector3::new(-0.18, 0.083, 0.0));
    assert_eq!(hips[3], Vector3::new(-0.18, -0.083, 0.0));
    let left = robot.link_ends_in_body(&leg, LegCorner::FrontLeft, &q);
    let right = robot.link_ends_in_body(&leg, LegCorner::FrontRight, &q);
    for (l, r) in left.iter().zip(&right) {
        approx::assert_relative_eq!(l.x, r.x, epsilon = 1e-15);
        approx::assert_relative_eq!(l.y, -r.y, epsilon = 1e-15);
        approx::assert_relative_eq!(l.z, r.z, epsilon = 1e-15);
    }
    // Link d points away from the body on both sides.
    assert!(left[1].y > left[0].y && right[1].y < right[0].y);
    let _ = leg.link_ends(&q);
}
