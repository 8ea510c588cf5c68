//! Benchmarks of `gantry_tau::dynamics` (criterion).
//!
//! Targets (issue 3): paper inverse dynamics incl. eqs. (13)–(14) ≤ 150 ns; general-model
//! M, h, Q_g ≤ 2 µs; general forward dynamics incl. a warm-started FK ≤ 3 µs.
//!
//! `cargo bench -p gantry-tau --bench dynamics` measures wall time. On a loaded machine set
//! `GANTRY_BENCH_CPU=1` to measure the benchmark thread's CPU time instead
//! (`CLOCK_THREAD_CPUTIME_ID`), which does not count the time the thread waits for a core.

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput};
use gantry_tau::dynamics::{DynamicsError, general, nonparallel, paper};
use gantry_tau::kinematics::{Workspace, general as kin};
use gantry_tau::kinematics::{chain, general_diff};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>) {
    let x = Vec3::new(0.7, 2.3, -0.7);
    let xd = Vec3::new(0.5, -0.3, 0.4);
    let xdd = Vec3::new(3.0, 4.0, -5.0);

    let ideal = samples::ideal();
    let pm = ChainModel::parallel(&ideal, None).unwrap();
    let q = chain::inverse(&pm, &x).unwrap();
    let (qd, qdd) =
        gantry_tau::kinematics::chain_diff::joint_motion(&pm, &x, &q, &xd, &xdd).unwrap();
    c.bench_function("paper::inverse_tcp (IK, eqs. 12-13, 11)", |b| {
        b.iter(|| {
            paper::inverse_tcp(
                black_box(&pm),
                black_box(&x),
                black_box(&xd),
                black_box(&xdd),
            )
        })
    });
    c.bench_function("paper::inverse_joint (FK, eqs. 13-14, 11)", |b| {
        b.iter(|| {
            paper::inverse_joint(
                black_box(&pm),
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
            )
        })
    });
    c.bench_function("kinematics::chain::inverse (IK alone)", |b| {
        b.iter(|| chain::inverse(black_box(&pm), black_box(&x)))
    });
    c.bench_function("kinematics::chain::forward (FK alone)", |b| {
        b.iter(|| chain::forward(black_box(&pm), black_box(&q)))
    });
    let tau = paper::inverse_joint(&pm, &q, &qd, &qdd).unwrap();
    c.bench_function("paper::forward", |b| {
        b.iter(|| {
            paper::forward(
                black_box(&pm),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    let lth = samples::lth_prototype();
    let nm = ChainModel::nonparallel(&lth);
    c.bench_function("nonparallel::inverse_tcp", |b| {
        b.iter(|| {
            nonparallel::inverse_tcp(
                black_box(&nm),
                black_box(&x),
                black_box(&xd),
                black_box(&xdd),
            )
        })
    });

    let robot = samples::sec2d_test();
    let sol = kin::inverse(&robot, &x, &mut Workspace::default()).unwrap();
    let (gqd, gqdd) = general_diff::joint_motion(&robot, &sol, &xd, &xdd).unwrap();
    c.bench_function("general::terms (M, h, Q_g)", |b| {
        b.iter(|| {
            let motion = black_box(&sol)
                .motion(&robot, black_box(&gqd))
                .map_err(DynamicsError::from)?;
            general::terms(black_box(&robot), &motion)
        })
    });
    c.bench_function("general::inverse", |b| {
        b.iter(|| {
            let motion = black_box(&sol)
                .motion(&robot, black_box(&gqd))
                .map_err(DynamicsError::from)?;
            general::inverse(black_box(&robot), &motion, black_box(&gqdd))
        })
    });
    let gtau = general::inverse(&robot, &sol.motion(&robot, &gqd).unwrap(), &gqdd).unwrap();
    c.bench_function("general::forward (given state)", |b| {
        b.iter(|| {
            let motion = black_box(&sol)
                .motion(&robot, black_box(&gqd))
                .map_err(DynamicsError::from)?;
            general::forward(black_box(&robot), &motion, black_box(&gtau))
        })
    });
    // Warm start as in a 1 kHz simulation: the pose of the previous step, 1 ms earlier.
    let q_prev = sol.q() - gqd * 1e-3;
    let prev = *kin::forward(
        &robot,
        &q_prev,
        &mut Workspace::starting_at(&q_prev, sol.pose()),
    )
    .unwrap()
    .pose();
    c.bench_function("general FK warm + forward dynamics", |b| {
        b.iter(|| {
            let q = black_box(sol.q());
            let state = kin::forward(
                black_box(&robot),
                q,
                &mut Workspace::starting_at(q, black_box(&prev)),
            )?;
            let motion = state
                .motion(&robot, black_box(&gqd))
                .map_err(DynamicsError::from)?;
            general::forward(&robot, &motion, black_box(&gtau))
        })
    });
    c.bench_function("kinematics::general::forward (warm FK alone)", |b| {
        b.iter(|| {
            let q = black_box(sol.q());
            kin::forward(
                black_box(&robot),
                q,
                &mut Workspace::starting_at(q, black_box(&prev)),
            )
        })
    });
    let mut ws = Workspace::default();
    c.bench_function(
        "kinematics::general::forward (warm FK alone, reused workspace)",
        |b| {
            b.iter(|| {
                let q = black_box(sol.q());
                ws.start_at(q, black_box(&prev));
                kin::forward(black_box(&robot), q, &mut ws)
            })
        },
    );
}

/// `struct timespec` of Linux on 64-bit targets.
#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// `CLOCK_THREAD_CPUTIME_ID` on Linux.
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

/// CPU time of the calling thread, ns (0 if the clock is unavailable).
fn thread_cpu_ns() -> u64 {
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable `struct timespec`; the call only writes into it.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &raw mut ts) };
    if rc == 0 {
        u64::try_from(ts.tv_sec).unwrap_or(0) * 1_000_000_000
            + u64::try_from(ts.tv_nsec).unwrap_or(0)
    } else {
        0
    }
}

/// Thread CPU time as a criterion measurement (values in ns, formatted like wall time).
struct CpuTime;

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns (cpu)")
        } else if typical < 1e6 {
            (1e-3, "µs (cpu)")
        } else {
            (1e-6, "ms (cpu)")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "ns (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    #[allow(clippy::cast_precision_loss)]
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

fn main() {
    if std::env::var_os("GANTRY_BENCH_CPU").is_some() {
        let mut c = Criterion::default()
            .with_measurement(CpuTime)
            .configure_from_args();
        bench(&mut c);
        c.final_summary();
    } else {
        let mut c = Criterion::default()
            .with_measurement(WallTime)
            .configure_from_args();
        bench(&mut c);
        c.final_summary();
    }
}
