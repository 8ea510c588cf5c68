//! The paper's calibration results: [Dressler2007, Table I], the one copy in the workspace.
//!
//! The sample robots are written from it (`tools/make_samples.py`: the LTH prototype's
//! non-parallel model is the non-parallel column, the ideal robot's parallel model the parallel
//! column), the tests compare them with it, and `reproduce` prints it next to its own results.

use serde::Serialize;

/// One chain's row of [Dressler2007, Table I] (tracker frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TableIChain {
    /// $L_i$, m.
    pub length: f64,
    /// $a_i = (-d_{i,x},\ Y_i^0 - d_{i,y},\ Z_i^0 - d_{i,z})$, m.
    pub offset: [f64; 3],
    /// $c_i = s_i u_i$ (unit track direction times track scale, not a unit vector); `None` in
    /// the parallel column, whose tracks share one $c$ the table does not print. Serialised as
    /// `direction`.
    #[serde(rename = "direction")]
    pub c: Option<[f64; 3]>,
    /// $V_i$, the cost of eq. (15), m⁴.
    pub cost: f64,
}

/// [Dressler2007, Table I]: the calibrated parameters of both models, chains 1–3.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TableI {
    /// The parallel model (eqs. (1)–(2)).
    pub parallel: [TableIChain; 3],
    /// The non-parallel model (eq. (3)).
    pub nonparallel: [TableIChain; 3],
}

/// Table I of `[Dressler2007]` (Dressler, Robertsson, Johansson, *Accuracy of Kinematic and
/// Dynamic Models of a Gantry-Tau Parallel Kinematic Robot*, ICRA 2007): the parallel and the
/// non-parallel model calibrated on the LTH prototype's laser-tracker measurements.
pub const TABLE_I: TableI = TableI {
    parallel: [
        TableIChain {
            length: 2.0613,
            offset: [-1.8093, 3.5095, 0.0040631],
            c: None,
            cost: 9.2981e-5,
        },
        TableIChain {
            length: 2.0662,
            offset: [-1.8688, 2.2455, 0.20754],
            c: None,
            cost: 8.1309e-4,
        },
        TableIChain {
            length: 2.0632,
            offset: [-1.8109, 3.2774, -1.4436],
            c: None,
            cost: 5.8639e-4,
        },
    ],
    nonparallel: [
        TableIChain {
            length: 2.0608,
            offset: [-1.8089, 3.5093, 0.0038717],
            c: Some([0.99935, -0.029265, -0.0021529]),
            cost: 7.2422e-5,
        },
        TableIChain {
            length: 2.0633,
            offset: [-1.8656, 2.2456, 0.20735],
            c: Some([0.99901, -0.026378, -0.0044864]),
            cost: 7.4559e-5,
        },
        TableIChain {
            length: 2.0611,
            offset: [-1.8086, 3.2774, -1.4434],
            c: Some([0.99966, -0.029618, -0.0013514]),
            cost: 3.4325e-5,
        },
    ],
};
