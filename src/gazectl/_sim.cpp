// Python bindings of the gazectl closed-loop simulator (src/sim, Pinocchio header-only).
// Bindings only: the loop lives in src/sim, the law in include/gazectl/control.hpp. The public
// Python API is gazectl.simulate; the functions here are private (validated there too).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "sim/closed_loop.hpp"
#include "sim/stereo_loop.hpp"
#include "sim/stereo_plant.hpp"
#include "sim/torso.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using gazectl::HeadModel;
using gazectl::JointMatrix;
using gazectl::JointVector;

namespace {

// The recorded events of a run as a list of dicts (tick, t, kind, message).
nb::list events_out(const std::vector<gazectl::sim::Event>& events) {
  nb::list ev;
  for (const auto& e : events) {
    nb::dict d;
    d["tick"] = e.tick;
    d["t"] = e.t;
    d["kind"] = e.kind;
    d["message"] = e.message;
    ev.append(d);
  }
  return ev;
}

// Where a run's time went [s]; `ik_key` names the per-tick IK/controller share.
nb::dict timing_out(const gazectl::sim::Timing& timing, const char* ik_key) {
  nb::dict tm;
  tm[ik_key] = timing.ik;
  tm["dynamics"] = timing.dynamics;
  tm["integration"] = timing.integration;
  tm["other"] = timing.other;
  tm["total"] = timing.total;
  return tm;
}

using InVec5 = nb::ndarray<const double, nb::shape<5>, nb::c_contig, nb::device::cpu>;
using InVec3 = nb::ndarray<const double, nb::shape<3>, nb::c_contig, nb::device::cpu>;
using InN3 = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;

template <typename T>
nb::ndarray<nb::numpy, T> new_array(std::initializer_list<size_t> shape, T** data) {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  T* buf = new T[n > 0 ? n : 1]();
  nb::capsule owner(buf, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  *data = buf;
  return nb::ndarray<nb::numpy, T>(buf, shape.size(), shape.begin(), owner);
}

JointVector vec5(const InVec5& a) {
  JointVector v;
  for (int i = 0; i < 5; ++i) v[i] = a(i);
  return v;
}

gazectl::SmcGains gains(const InVec3& a) { return gazectl::SmcGains{a(0), a(1), a(2)}; }

gazectl::SwitchFunction switch_function(int s) {
  if (s < 0 || s > 2) throw std::invalid_argument("switch must be 0 (sign), 1 (sat) or 2 (paper), got " + std::to_string(s));
  return static_cast<gazectl::SwitchFunction>(s);
}

nb::ndarray<nb::numpy, double> mat5_out(const JointMatrix& M) {
  double* d;
  auto a = new_array<double>({5, 5}, &d);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) d[5 * r + c] = M(r, c);
  return a;
}

nb::ndarray<nb::numpy, double> vec5_out(const JointVector& v) {
  double* d;
  auto a = new_array<double>({5}, &d);
  for (int i = 0; i < 5; ++i) d[i] = v[i];
  return a;
}

nb::tuple run_impl(const HeadModel& model, const InN3& targets, const InVec5& q0, const InVec5& qd0, double rate,
                   int substeps, bool gravity, bool torque_limits, bool feedforward, const InVec3& neck,
                   const InVec3& eye, int switching, int rule, double roll, const gazectl::sim::TorsoTrack* torso,
                   const gazectl::sim::TorsoOptions& topt) {
  gazectl::sim::LoopConfig c;
  c.rate = rate;
  c.substeps = substeps;
  c.gravity = gravity;
  c.torque_limits = torque_limits;
  c.feedforward = feedforward;
  c.law.neck = gains(neck);
  c.law.eye = gains(eye);
  c.law.switching = switch_function(switching);
  if (rule != 0 && rule != 1) throw std::invalid_argument("rule must be 0 (no_side_tilt) or 1 (fixed_roll)");
  c.neck.rule = static_cast<gazectl::NeckRule>(rule);
  c.neck.roll = roll;
  c.q0 = vec5(q0);
  c.qd0 = vec5(qd0);
  gazectl::sim::validate(model, c);
  const size_t n = targets.shape(0);
  if (n < 1) throw std::invalid_argument("targets must have at least one row");
  if (torso && torso->rows != 2L * substeps * static_cast<long>(n - 1) + 1)
    throw std::invalid_argument("torso track must have 2 * substeps * (N - 1) + 1 rows, got " +
                                std::to_string(torso->rows));
  gazectl::sim::Recording r;
  auto T = new_array<double>({n}, &r.t);
  auto TG = new_array<double>({n, 3}, &r.target);
  auto Q = new_array<double>({n, 5}, &r.q);
  auto QD = new_array<double>({n, 5}, &r.qd);
  auto QDES = new_array<double>({n, 5}, &r.q_des);
  auto TAU = new_array<double>({n, 5}, &r.tau);
  auto S = new_array<double>({n, 5}, &r.S);
  auto GP = new_array<double>({n, 3}, &r.gaze_point);
  auto GE = new_array<double>({n}, &r.gaze_error);
  auto FE = new_array<double>({n}, &r.face_error);
  auto ST = new_array<std::uint8_t>({n}, &r.ik_status);
  auto SAT = new_array<std::uint8_t>({n}, &r.tau_saturated);
  auto LIM = new_array<std::uint8_t>({n}, &r.at_limit);
  nb::dict rec;
  if (torso) {
    rec["torso"] = new_array<double>({n, 3}, &r.torso_q);
    rec["side_tilt_world"] = new_array<double>({n}, &r.side_tilt_world);
  }
  std::vector<gazectl::sim::Event> events;
  gazectl::sim::Timing timing;
  {
    nb::gil_scoped_release release;
    gazectl::sim::run(model, c, targets.data(), static_cast<long>(n), r, &events, &timing, torso, topt);
  }
  rec["t"] = T;
  rec["target"] = TG;
  rec["q"] = Q;
  rec["qd"] = QD;
  rec["q_des"] = QDES;
  rec["tau"] = TAU;
  rec["S"] = S;
  rec["gaze_point"] = GP;
  rec["gaze_error"] = GE;
  rec["face_error"] = FE;
  rec["ik_status"] = ST;
  rec["tau_saturated"] = SAT;
  rec["at_limit"] = LIM;
  return nb::make_tuple(rec, events_out(events), timing_out(timing, "ik"));
}

gazectl::sim::TorsoState torso_state(const InVec3& q, const InVec3& v, const InVec3& a) {
  gazectl::sim::TorsoState s;
  for (int i = 0; i < 3; ++i) {
    s.q[i] = q(i);
    s.v[i] = v(i);
    s.a[i] = a(i);
  }
  return s;
}

nb::ndarray<nb::numpy, double> mat4_out(const gazectl::Transform& T) {
  double* d;
  auto a = new_array<double>({4, 4}, &d);
  const gazectl::Mat4 H = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) d[4 * r + c] = H(r, c);
  return a;
}

using InVec6 = nb::ndarray<const double, nb::shape<6>, nb::c_contig, nb::device::cpu>;

gazectl::StereoVector vec6(const InVec6& a) {
  gazectl::StereoVector v;
  for (int i = 0; i < 6; ++i) v[i] = a(i);
  return v;
}

template <int R, int C, typename M>
nb::ndarray<nb::numpy, double> mat_out(const M& m) {
  double* d;
  auto a = C == 1 ? new_array<double>({static_cast<size_t>(R)}, &d)
                  : new_array<double>({static_cast<size_t>(R), static_cast<size_t>(C)}, &d);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) d[C * r + c] = m(r, c);
  return a;
}

nb::tuple run_stereo_impl(gazectl::GazeController& ctl, const InN3& targets, const InVec6& q0, const InVec6& qd0,
                          int substeps, bool gravity, bool torque_limits) {
  gazectl::sim::StereoLoopConfig c;
  c.substeps = substeps;
  c.gravity = gravity;
  c.torque_limits = torque_limits;
  c.q0 = vec6(q0);
  c.qd0 = vec6(qd0);
  gazectl::sim::validate(ctl.head(), c);
  const size_t n = targets.shape(0);
  if (n < 1) throw std::invalid_argument("targets must have at least one row");
  gazectl::sim::StereoRecording r;
  nb::dict rec;
  rec["t"] = new_array<double>({n}, &r.t);
  rec["target"] = new_array<double>({n, 3}, &r.target);
  rec["q"] = new_array<double>({n, 6}, &r.q);
  rec["qd"] = new_array<double>({n, 6}, &r.qd);
  rec["q_des"] = new_array<double>({n, 6}, &r.q_des);
  rec["tau"] = new_array<double>({n, 6}, &r.tau);
  rec["S"] = new_array<double>({n, 6}, &r.S);
  rec["gaze_error_right"] = new_array<double>({n}, &r.gaze_error_right);
  rec["gaze_error_left"] = new_array<double>({n}, &r.gaze_error_left);
  rec["fixation"] = new_array<double>({n, 3}, &r.fixation);
  rec["fixation_error"] = new_array<double>({n}, &r.fixation_error);
  rec["ik_status"] = new_array<std::uint8_t>({n}, &r.ik_status);
  rec["motion_done"] = new_array<std::uint8_t>({n}, &r.motion_done);
  rec["tau_saturated"] = new_array<std::uint8_t>({n}, &r.tau_saturated);
  rec["at_limit"] = new_array<std::uint8_t>({n}, &r.at_limit);
  std::vector<gazectl::sim::Event> events;
  gazectl::sim::Timing timing;
  {
    nb::gil_scoped_release release;
    gazectl::sim::run_stereo(ctl, c, targets.data(), static_cast<long>(n), r, &events, &timing);
  }
  return nb::make_tuple(rec, events_out(events), timing_out(timing, "controller"));
}

}  // namespace

NB_MODULE(_sim, m) {
  m.doc() = "gazectl closed-loop simulator (bindings only; use gazectl.simulate)";
  m.attr("GRAVITY") = gazectl::sim::kGravity;

  m.def(
      "run",
      [](const HeadModel& model, const InN3& targets, const InVec5& q0, const InVec5& qd0, double rate, int substeps,
         bool gravity, bool torque_limits, bool feedforward, const InVec3& neck, const InVec3& eye, int switching,
         int rule, double roll) {
        return run_impl(model, targets, q0, qd0, rate, substeps, gravity, torque_limits, feedforward, neck, eye,
                        switching, rule, roll, nullptr, gazectl::sim::TorsoOptions());
      },
      "model"_a, "targets"_a, "q0"_a, "qd0"_a, "rate"_a, "substeps"_a, "gravity"_a, "torque_limits"_a,
      "feedforward"_a, "neck"_a, "eye"_a, "switch"_a, "rule"_a, "roll"_a,
      "The closed loop over N ticks; returns (recording dict, events list, timing dict [s]).");

  m.def(
      "run_torso",
      [](const HeadModel& model, const InN3& targets, const InVec5& q0, const InVec5& qd0, double rate, int substeps,
         bool gravity, bool torque_limits, bool feedforward, const InVec3& neck, const InVec3& eye, int switching,
         int rule, double roll, const InN3& torso_q, const InN3& torso_v, const InN3& torso_a, bool compensate,
         bool base_dynamics, int level) {
        if (level != 0 && level != 1) throw std::invalid_argument("level must be 0 (torso) or 1 (gravity)");
        const size_t rows = torso_q.shape(0);
        if (torso_v.shape(0) != rows || torso_a.shape(0) != rows)
          throw std::invalid_argument("torso_q, torso_v and torso_a must have the same number of rows");
        gazectl::sim::TorsoTrack tr{torso_q.data(), torso_v.data(), torso_a.data(), static_cast<long>(rows)};
        gazectl::sim::TorsoOptions o;
        o.compensate = compensate;
        o.base_dynamics = base_dynamics;
        o.level = static_cast<gazectl::sim::Level>(level);
        return run_impl(model, targets, q0, qd0, rate, substeps, gravity, torque_limits, feedforward, neck, eye,
                        switching, rule, roll, &tr, o);
      },
      "model"_a, "targets"_a, "q0"_a, "qd0"_a, "rate"_a, "substeps"_a, "gravity"_a, "torque_limits"_a,
      "feedforward"_a, "neck"_a, "eye"_a, "switch"_a, "rule"_a, "roll"_a, "torso_q"_a, "torso_v"_a, "torso_a"_a,
      "compensate"_a, "base_dynamics"_a, "level"_a,
      "The closed loop on a moving torso (targets in the world); torso rows every half substep.");

  m.def(
      "torso_base_pose",
      [](const InVec3& theta) {
        gazectl::sim::TorsoVector t;
        for (int i = 0; i < 3; ++i) t[i] = theta(i);
        return mat4_out(gazectl::sim::TorsoChain().world_base(t));
      },
      "theta"_a, "T_world_base(theta) = A(theta) A(0)^-1 (4, 4) for torso angles [rad] (pitch, roll, yaw).");

  m.def(
      "torso_terms",
      [](const HeadModel& model, const InVec3& tq, const InVec3& tv, const InVec3& ta, const InVec5& q,
         const InVec5& qd, bool gravity) {
        gazectl::sim::TorsoPlant plant(model, gravity, true);
        JointMatrix M;
        JointVector b;
        plant.terms(vec5(q), vec5(qd), torso_state(tq, tv, ta), &M, &b);
        return nb::make_tuple(mat5_out(M), vec5_out(b));
      },
      "model"_a, "torso_q"_a, "torso_v"_a, "torso_a"_a, "q"_a, "qd"_a, "gravity"_a = true,
      "(M_hh (5, 5), b_h + M_ht a_t (5,)) of the 8-DOF plant with the torso prescribed.");

  m.def(
      "torso_forward",
      [](const HeadModel& model, const InVec3& tq, const InVec3& tv, const InVec3& ta, const InVec5& q,
         const InVec5& qd, const InVec5& tau, bool gravity) {
        gazectl::sim::TorsoPlant plant(model, gravity, true);
        return vec5_out(plant.forward(vec5(q), vec5(qd), torso_state(tq, tv, ta), vec5(tau)));
      },
      "model"_a, "torso_q"_a, "torso_v"_a, "torso_a"_a, "q"_a, "qd"_a, "tau"_a, "gravity"_a = true,
      "The head's accelerations [rad/s^2] on the prescribed torso.");

  // Debug/test access to the C++ Pinocchio model.
  m.def(
      "dynamics_terms",
      [](const HeadModel& model, const InVec5& q, const InVec5& qd, bool gravity) {
        gazectl::sim::Plant plant(model, gravity, true);
        JointMatrix M;
        JointVector b;
        plant.terms(vec5(q), vec5(qd), &M, &b);
        return nb::make_tuple(mat5_out(M), vec5_out(b));
      },
      "model"_a, "q"_a, "qd"_a, "gravity"_a = true, "(M(q) (5, 5), C(q, qd) qd + G(q) (5,)) by the C++ model.");

  m.def(
      "forward_dynamics",
      [](const HeadModel& model, const InVec5& q, const InVec5& qd, const InVec5& tau, bool gravity) {
        gazectl::sim::Plant plant(model, gravity, true);
        return nb::make_tuple(vec5_out(plant.forward(vec5(q), vec5(qd), vec5(tau))),
                              vec5_out(plant.forward_aba(vec5(q), vec5(qd), vec5(tau))));
      },
      "model"_a, "q"_a, "qd"_a, "tau"_a, "gravity"_a = true,
      "qdd on the C++ model: (the plant's M^-1 (tau - b), ABA).");

  m.def(
      "model_info",
      [](const HeadModel& model, bool gravity) {
        const gazectl::sim::Model pm = gazectl::sim::to_pinocchio(model, gravity);
        nb::dict d;
        d["nq"] = pm.nq;
        d["nv"] = pm.nv;
        d["njoints"] = pm.njoints;
        nb::list names, shortnames, frames, masses;
        for (int i = 0; i < pm.njoints; ++i) {
          names.append(pm.names[i]);
          shortnames.append(pm.joints[i].shortname());
          masses.append(pm.inertias[i].mass());
        }
        for (const auto& f : pm.frames) frames.append(nb::make_tuple(f.name, static_cast<int>(f.parentJoint)));
        d["names"] = names;
        d["joint_types"] = shortnames;
        d["frames"] = frames;
        d["masses"] = masses;
        auto vec = [](const Eigen::VectorXd& v) {
          double* p;
          auto a = new_array<double>({static_cast<size_t>(v.size())}, &p);
          for (Eigen::Index i = 0; i < v.size(); ++i) p[i] = v[i];
          return a;
        };
        d["lowerPositionLimit"] = vec(pm.lowerPositionLimit);
        d["upperPositionLimit"] = vec(pm.upperPositionLimit);
        d["lowerVelocityLimit"] = vec(pm.lowerVelocityLimit);
        d["upperVelocityLimit"] = vec(pm.upperVelocityLimit);
        d["lowerEffortLimit"] = vec(pm.lowerEffortLimit);
        d["upperEffortLimit"] = vec(pm.upperEffortLimit);
        d["gravity"] = vec(pm.gravity.toVector());
        return d;
      },
      "model"_a, "gravity"_a = true, "The C++ Pinocchio model's data (names, joint types, frames, limits, gravity).");

  m.def(
      "rollout",
      [](const HeadModel& model, const InVec5& q0, const InVec5& qd0, const InVec5& tau, double rate, int substeps,
         long ticks, bool gravity, bool joint_limits) {
        if (!(rate > 0.0) || substeps < 1 || ticks < 1)
          throw std::invalid_argument("rollout needs rate > 0, substeps >= 1, ticks >= 1");
        gazectl::sim::Plant plant(model, gravity, joint_limits);
        const size_t n = static_cast<size_t>(ticks);
        double *qo, *qdo;
        auto Q = new_array<double>({n, 5}, &qo);
        auto QD = new_array<double>({n, 5}, &qdo);
        JointVector q = vec5(q0), qd = vec5(qd0);
        const JointVector t = vec5(tau);
        {
          nb::gil_scoped_release release;
          for (size_t k = 0; k < n; ++k) {
            for (int i = 0; i < 5; ++i) {
              qo[5 * k + i] = q[i];
              qdo[5 * k + i] = qd[i];
            }
            if (k + 1 < n) plant.step(&q, &qd, t, 1.0 / rate / substeps, substeps);
          }
        }
        return nb::make_tuple(Q, QD);
      },
      "model"_a, "q0"_a, "qd0"_a, "tau"_a, "rate"_a, "substeps"_a, "ticks"_a, "gravity"_a, "joint_limits"_a,
      "The plant alone under a constant torque: (q (N, 5), qd (N, 5)) at the ticks.");

  // ---- the stereo head ----
  m.def("run_stereo", &run_stereo_impl, "controller"_a, "targets"_a, "q0"_a, "qd0"_a, "substeps"_a, "gravity"_a,
        "torque_limits"_a,
        "The stereo closed loop with a _core.GazeController: (recording dict, events list, timing dict [s]).");
  m.def(
      "stereo_terms",
      [](const gazectl::StereoHead& s, const InVec6& q, const InVec6& qd, bool gravity) {
        gazectl::sim::StereoPlant plant(s, gravity, true);
        gazectl::StereoMatrix M;
        gazectl::StereoVector b;
        plant.terms(vec6(q), vec6(qd), &M, &b);
        return nb::make_tuple(mat_out<6, 6>(M), mat_out<6, 1>(b));
      },
      "stereo"_a, "q"_a, "qd"_a, "gravity"_a = true, "(M (6, 6), b (6,)) in the stereo coordinates.");
  m.def(
      "stereo_physical_terms",
      [](const gazectl::StereoHead& s, const InVec6& qp, const InVec6& vp, bool gravity) {
        gazectl::sim::StereoPlant plant(s, gravity, true);
        gazectl::StereoMatrix M;
        gazectl::StereoVector b;
        plant.physical_terms(vec6(qp), vec6(vp), &M, &b);
        return nb::make_tuple(mat_out<6, 6>(M), mat_out<6, 1>(b), mat_out<6, 6>(plant.T()));
      },
      "stereo"_a, "qp"_a, "vp"_a, "gravity"_a = true,
      "(M_p (6, 6), b_p (6,), T (6, 6)) of the physical tree (pitch, roll, yaw, tilt, pan_r, pan_l).");
  m.def(
      "stereo_rollout",
      [](const gazectl::StereoHead& s, const InVec6& q0, const InVec6& qd0, const InVec6& tau, double rate, int substeps,
         long ticks, bool gravity, bool joint_limits) {
        if (!(rate > 0.0) || substeps < 1 || ticks < 1)
          throw std::invalid_argument("stereo_rollout needs rate > 0, substeps >= 1, ticks >= 1");
        gazectl::sim::StereoPlant plant(s, gravity, joint_limits);
        const size_t n = static_cast<size_t>(ticks);
        double *qo, *qdo;
        auto Q = new_array<double>({n, 6}, &qo);
        auto QD = new_array<double>({n, 6}, &qdo);
        gazectl::StereoVector q = vec6(q0), qd = vec6(qd0);
        const gazectl::StereoVector t = vec6(tau);
        {
          nb::gil_scoped_release release;
          for (size_t k = 0; k < n; ++k) {
            for (int i = 0; i < 6; ++i) {
              qo[6 * k + i] = q[i];
              qdo[6 * k + i] = qd[i];
            }
            if (k + 1 < n) plant.step(&q, &qd, t, 1.0 / rate / substeps, substeps);
          }
        }
        return nb::make_tuple(Q, QD);
      },
      "stereo"_a, "q0"_a, "qd0"_a, "tau"_a, "rate"_a, "substeps"_a, "ticks"_a, "gravity"_a, "joint_limits"_a,
      "The stereo plant alone under a constant generalised force: (q (N, 6), qd (N, 6)).");
}
