//! The model parameters a fit may change: the paper's list (body and wheel mass, suspension
//! stiffness and damping, joint softness) and the traction and actuation terms of
//! [`Response`](crate::vehicle::Response). Each maps a unit coordinate to its value inside a
//! search range, so the optimiser works on one well-scaled cube whatever the units.

use crate::scenario::Term;
use crate::vehicle::VehicleSpec;

/// One fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Param {
    /// Chassis mass, kg (`body.mass`).
    BodyMass,
    /// Mass of each wheel, kg (`wheel.mass`), carried with the chassis.
    WheelMass,
    /// Spring rate, N/m (`suspension.stiffness`).
    Stiffness,
    /// Damper rate, N*s/m (`suspension.damping`).
    Damping,
    /// Series compliance, m/N (`suspension.softness`).
    Softness,
    /// Multiplier on the terrain's friction (`response.friction_scale`).
    FrictionScale,
    /// Slope of the slip law, 1/(m/s) (`response.slip_stiffness`).
    SlipStiffness,
    /// Rolling-resistance coefficient (`response.rolling_resistance`).
    RollingResistance,
    /// Rim speed per commanded speed (`response.speed_gain`).
    SpeedGain,
    /// Curvature steered per commanded curvature (`response.curvature_gain`).
    CurvatureGain,
    /// Share of a side slope's pull the tyres hold without creeping (`response.lateral_hold`).
    LateralHold,
}

/// How a unit coordinate becomes a value.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scale {
    /// `lo * (hi / lo)^u`: for quantities known to a factor.
    Log,
    /// `lo + (hi - lo) * u`: for terms that may be zero.
    Linear,
}

impl Param {
    /// Every parameter, in the order a fit reports them.
    pub const ALL: [Param; 11] = [
        Param::BodyMass,
        Param::WheelMass,
        Param::Stiffness,
        Param::Damping,
        Param::Softness,
        Param::FrictionScale,
        Param::SlipStiffness,
        Param::RollingResistance,
        Param::SpeedGain,
        Param::CurvatureGain,
        Param::LateralHold,
    ];

    /// The vehicle-file field it sets.
    pub fn field(self) -> &'static str {
        match self {
            Param::BodyMass => "body.mass",
            Param::WheelMass => "wheel.mass",
            Param::Stiffness => "suspension.stiffness",
            Param::Damping => "suspension.damping",
            Param::Softness => "suspension.softness",
            Param::FrictionScale => "response.friction_scale",
            Param::SlipStiffness => "response.slip_stiffness",
            Param::RollingResistance => "response.rolling_resistance",
            Param::SpeedGain => "response.speed_gain",
            Param::CurvatureGain => "response.curvature_gain",
            Param::LateralHold => "response.lateral_hold",
        }
    }

    /// The response term it is, if it is one: what a particle can draw as model uncertainty.
    pub fn term(self) -> Option<Term> {
        match self {
            Param::FrictionScale => Some(Term::FrictionScale),
            Param::SlipStiffness => Some(Term::SlipStiffness),
            Param::RollingResistance => Some(Term::RollingResistance),
            Param::SpeedGain => Some(Term::SpeedGain),
            Param::CurvatureGain => Some(Term::CurvatureGain),
            Param::LateralHold => Some(Term::LateralHold),
            _ => None,
        }
    }

    pub fn get(self, v: &VehicleSpec) -> f64 {
        match (self, self.term()) {
            (_, Some(t)) => t.get(&v.response),
            (Param::BodyMass, _) => v.body.mass,
            (Param::WheelMass, _) => v.wheel.mass,
            (Param::Stiffness, _) => v.suspension.stiffness,
            (Param::Damping, _) => v.suspension.damping,
            _ => v.suspension.softness,
        }
    }

    pub fn set(self, v: &mut VehicleSpec, x: f64) {
        let slot = match (self, self.term()) {
            (_, Some(t)) => return t.set(&mut v.response, x),
            (Param::BodyMass, _) => &mut v.body.mass,
            (Param::WheelMass, _) => &mut v.wheel.mass,
            (Param::Stiffness, _) => &mut v.suspension.stiffness,
            (Param::Damping, _) => &mut v.suspension.damping,
            _ => &mut v.suspension.softness,
        };
        *slot = x;
    }

    /// The search range around the starting vehicle `base`: masses and suspension rates within
    /// a factor of 4 (a model that far off is a different vehicle), the terms that may vanish
    /// from 0, the gains within the ranges `check` accepts.
    fn range(self, base: &VehicleSpec) -> (f64, f64, Scale) {
        let wheels = base.wheels.len().max(1) as f64;
        let around = |x: f64| (x / 4.0, x * 4.0, Scale::Log);
        match self {
            Param::BodyMass => around(base.body.mass),
            Param::Stiffness => around(base.suspension.stiffness),
            Param::Damping => around(base.suspension.damping.max(1.0)),
            Param::WheelMass => (0.0, base.body.mass / wheels, Scale::Linear),
            // Up to three times the spring's own compliance: the rate down to a quarter.
            Param::Softness => (0.0, 3.0 / base.suspension.stiffness, Scale::Linear),
            Param::FrictionScale => (0.25, 4.0, Scale::Log),
            Param::SlipStiffness => (0.5, 50.0, Scale::Log),
            Param::RollingResistance => (0.0, 0.3, Scale::Linear),
            Param::SpeedGain => (0.5, 1.5, Scale::Linear),
            Param::CurvatureGain => (0.5, 1.5, Scale::Linear),
            Param::LateralHold => (0.0, 1.0, Scale::Linear),
        }
    }

    /// The value at unit coordinate `u` (clamped to [0, 1]).
    pub fn value(self, base: &VehicleSpec, u: f64) -> f64 {
        let (lo, hi, scale) = self.range(base);
        let u = u.clamp(0.0, 1.0);
        match scale {
            Scale::Log => lo * (hi / lo).powf(u),
            Scale::Linear => lo + (hi - lo) * u,
        }
    }

    /// The unit coordinate of `x` (the starting point of a fit), clamped into the range.
    pub fn unit(self, base: &VehicleSpec, x: f64) -> f64 {
        let (lo, hi, scale) = self.range(base);
        let u = match scale {
            Scale::Log => (x.max(lo) / lo).ln() / (hi / lo).ln(),
            Scale::Linear => (x - lo) / (hi - lo),
        };
        u.clamp(0.0, 1.0)
    }
}

/// `base` with each of `params` set from its unit coordinate in `u`.
pub fn apply(base: &VehicleSpec, params: &[Param], u: &[f64]) -> VehicleSpec {
    let mut v = base.clone();
    for (p, &x) in params.iter().zip(u) {
        p.set(&mut v, p.value(base, x));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_and_value_invert_each_other() {
        let base = crate::scenario::load_vehicle(&crate::source::shipped("scenarios/vehicles/6wrb.ron")).unwrap();
        for p in Param::ALL {
            let x = p.value(&base, 0.37);
            assert!((p.unit(&base, x) - 0.37).abs() < 1e-9, "{p:?}");
            let at_start = p.value(&base, p.unit(&base, p.get(&base)));
            assert!(
                (at_start - p.get(&base)).abs() <= 1e-9 * p.get(&base).abs().max(1.0),
                "{p:?}"
            );
        }
    }
}
