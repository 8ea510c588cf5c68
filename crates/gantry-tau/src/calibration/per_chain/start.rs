//! The start of a calibration: the nominal model registered to the data, gross blunders screened.

use super::chains::MIN_POSES;
use super::options::CalibrationOptions;
use crate::calibration::data::Measurement;
use crate::calibration::registration::{Registration, register_pairs, transform_chains};
use crate::calibration::robust::{
    OutlierPolicy, SCREEN_THRESHOLD, inliers, outliers, robust_sigma,
};
use crate::kinematics::chain;
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel};

/// The nominal model in the measurement frame and the poses of the first fit.
#[derive(Clone)]
pub(super) struct Start {
    pub(super) registration: Option<Registration>,
    pub(super) chains: [Chain; 3],
    pub(super) use_it: Vec<bool>,
}

/// Registers the nominal model to the data; with [`OutlierPolicy::Reject`], screens gross
/// blunders by the registered nominal model's residuals ([`crate::calibration::robust`]) and
/// registers again without them.
pub(super) fn start(
    data: &[Measurement],
    s: &[f64],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Start {
    let mut use_it = vec![true; data.len()];
    // The nominal FK at every pose, once: for the registration and for the screen.
    let fk: Vec<Option<Vec3>> = if options.register {
        let q: Vec<Vec3> = data.iter().map(|m| m.q).collect();
        chain::forward_many(nominal, &q)
    } else {
        Vec::new()
    };
    let pairs = |keep: &[bool]| -> Vec<(Vec3, Vec3)> {
        fk.iter()
            .zip(data)
            .zip(keep)
            .filter_map(|((x, m), k)| x.filter(|_| *k).map(|x| (x, m.tcp)))
            .collect()
    };
    let mut registration = if options.register {
        register_pairs(&pairs(&use_it))
    } else {
        None
    };
    if let (Some(reg), OutlierPolicy::Reject) = (&registration, options.outliers.policy) {
        let residuals: Vec<Option<f64>> = fk
            .iter()
            .zip(data)
            .zip(s)
            .map(|((x, m), s)| x.map(|x| s * (reg.rotation * x + reg.translation - m.tcp).norm()))
            .collect();
        let sigma = robust_sigma(&residuals, options.outliers.min_sigma);
        let gross = outliers(&residuals, sigma, SCREEN_THRESHOLD * sigma);
        if !gross.is_empty() && data.len() - gross.len() >= MIN_POSES {
            use_it = inliers(data.len(), &gross);
            registration = register_pairs(&pairs(&use_it)).or(registration);
        }
    }
    let chains = registration
        .as_ref()
        .map_or(*nominal.chains(), |r| transform_chains(nominal, r));
    Start {
        registration,
        chains,
        use_it,
    }
}
