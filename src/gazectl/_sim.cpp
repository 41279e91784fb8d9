// Python bindings of the gazectl simulator (src/sim, Pinocchio header-only). Bindings only: the
// loop is src/sim/loop.hpp, the plant src/sim/rigid_plant.hpp, the tree include/gazectl/tree.hpp
// (its Pinocchio model src/sim/tree.hpp), the controller include/gazectl/controller.hpp. The public
// Python API is gazectl.sim; the functions here are private (validated there too).
//
// A run works on a COPY of the Python-owned controller (so nothing Python can touch is mutated
// while the GIL is released) and assigns the copy's end state back once the GIL is held again.
// A plant written in Python (PyPlant) is called with the GIL held throughout.
//
// A per-tick hook (a Python callable, loop step 2) is called as hook(k, t_k, controller) where
// `controller` is a reference to that copy (the core controller object: commanding it commands the
// loop's controller); the reference is valid during the run only. With the Pinocchio plant the GIL
// is taken for each call. Without a hook the loop is the plain one (NoHook).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ndarray_out.hpp"
#include "tree_dict.hpp"
#include "sim/csv.hpp"
#include "sim/erased.hpp"
#include "sim/loop.hpp"
#include "sim/rigid_plant.hpp"
#if defined(GAZECTL_WITH_MUJOCO)
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <mutex>

#include "sim/mujoco_pan_tilt.hpp"
#include "sim/mujoco_plant.hpp"
#endif

namespace nb = nanobind;
using namespace nb::literals;
using gazectl::HeadModel;
using gazectl::MonoGazeController;
using gazectl::PanTiltGazeController;
using gazectl::PanTiltHead;
using gazectl::StereoGazeController;
using gazectl::StereoHead;
using gazectl::Vec3;
using gazectl::sim::TorsoState;
using gazectl::sim::TorsoTrack;
using gazectl::sim::Tree;

namespace {

using InN3 = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

using gazectl_py::new_array;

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

nb::dict timing_out(const gazectl::sim::Timing& t) {
  nb::dict d;
  d["controller"] = t.controller;
  d["dynamics"] = t.dynamics;
  d["integration"] = t.integration;
  d["hook"] = t.hook;
  d["other"] = t.other;
  d["total"] = t.total;
  return d;
}

// A run's Python hook: hook(k, t, controller), taking the GIL for each call when the loop runs
// without it.
template <class C>
struct PyHook {
  const nb::object& hook;
  nb::object controller;
  bool acquire;
  void operator()(long k, double t, C&) const {
    if (acquire) {
      nb::gil_scoped_acquire gil;
      hook(k, t, controller);
    } else {
      hook(k, t, controller);
    }
  }
};

// The loop of controller type C against any plant and model (sim/erased.hpp): it compiles twice per
// controller (no hook, a hook), whatever the plant. `release_gil`: the loop runs without the GIL
// (the Pinocchio and MuJoCo plants; a Python plant needs it held).
template <class C>
void run_erased(C& ctl, gazectl::sim::AnyPlant<C::NM>& plant, gazectl::sim::AnyModel<C::NM>& model, bool release_gil,
                const gazectl::sim::Schedule& s, const gazectl::sim::Recording& r,
                const gazectl::sim::LoopOptions& opt, std::vector<gazectl::sim::Event>* events,
                gazectl::sim::Timing* timing, const nb::object& hook) {
  if (hook.is_none()) {
    if (release_gil) {
      nb::gil_scoped_release release;
      gazectl::sim::run(ctl, plant, model, s, r, opt, events, timing);
    } else {
      gazectl::sim::run(ctl, plant, model, s, r, opt, events, timing);
    }
    return;
  }
  PyHook<C> call{hook, nb::cast(&ctl, nb::rv_policy::reference), release_gil};
  if (release_gil) {
    nb::gil_scoped_release release;
    gazectl::sim::run(ctl, plant, model, s, r, opt, events, timing, call);
  } else {
    gazectl::sim::run(ctl, plant, model, s, r, opt, events, timing, call);
  }
}

// Runs the loop with the Python hook if there is one, else the plain loop; `ctl` is the loop's copy
// of the controller. `ReleaseGil`: the loop runs without the GIL, taking it for each hook call (the
// Pinocchio and MuJoCo plants); false for a plant written in Python, which needs it held.
template <bool ReleaseGil, class C, class Plant, class Model>
void run_loop(C& ctl, Plant& plant, Model& model, const gazectl::sim::Schedule& s, const gazectl::sim::Recording& r,
              const gazectl::sim::LoopOptions& opt, std::vector<gazectl::sim::Event>* events,
              gazectl::sim::Timing* timing, const nb::object& hook) {
  gazectl::sim::PlantRef<Plant> any_plant(plant);
  gazectl::sim::ModelRef<Model, C::NM> any_model(model);
  run_erased<C>(ctl, any_plant, any_model, ReleaseGil, s, r, opt, events, timing, hook);
}

template <int N>
Eigen::Matrix<double, N, 1> fixed(const Vec& v, const char* name) {
  if (v.size() != N)
    throw std::invalid_argument(std::string(name) + " must have " + std::to_string(N) + " entries, got " +
                                std::to_string(v.size()));
  return v;
}

template <int N>
Eigen::Matrix<double, N, N> fixed_mat(const Mat& m, const char* name) {
  if (m.rows() != N || m.cols() != N)
    throw std::invalid_argument(std::string(name) + " must be " + std::to_string(N) + "x" + std::to_string(N));
  return m;
}

// The prescribed torso track (rows of q, v, a), owning copies of the arrays.
struct Track {
  std::vector<double> q, v, a;
  TorsoTrack view;
  Track(const InN3& tq, const InN3& tv, const InN3& ta) {
    const size_t n = tq.shape(0);
    if (tv.shape(0) != n || ta.shape(0) != n) throw std::invalid_argument("torso q, v, a must have the same rows");
    q.assign(tq.data(), tq.data() + 3 * n);
    v.assign(tv.data(), tv.data() + 3 * n);
    a.assign(ta.data(), ta.data() + 3 * n);
    view = TorsoTrack{q.data(), v.data(), a.data(), static_cast<long>(n)};
  }
};

TorsoState base_state(const std::optional<Vec>& q, const std::optional<Vec>& v, const std::optional<Vec>& a) {
  TorsoState s;
  if (q) s.q = fixed<3>(*q, "torso_q");
  if (v) s.v = fixed<3>(*v, "torso_v");
  if (a) s.a = fixed<3>(*a, "torso_a");
  return s;
}

// The recorded arrays of one run.
template <class C>
struct Rec {
  gazectl::sim::Recording r;
  nb::dict arrays;
  Rec(size_t n, bool moving_base, bool measured) {
    constexpr size_t NC = C::N, NM = C::NM, E = C::kEyes;
    arrays["t"] = new_array<double>({n}, &r.t);
    arrays["target"] = new_array<double>({n, 3}, &r.target);
    arrays["q"] = new_array<double>({n, NC}, &r.q);
    arrays["qd"] = new_array<double>({n, NC}, &r.qd);
    arrays["q_des"] = new_array<double>({n, NC}, &r.q_des);
    arrays["qd_des"] = new_array<double>({n, NC}, &r.qd_des);
    arrays["tau"] = new_array<double>({n, NC}, &r.tau);
    arrays["S"] = new_array<double>({n, NC}, &r.S);
    arrays["q_motor"] = new_array<double>({n, NM}, &r.q_motor);
    arrays["tau_motor"] = new_array<double>({n, NM}, &r.tau_motor);
    if (measured) {
      arrays["q_meas"] = new_array<double>({n, NM}, &r.q_meas);
      arrays["qd_meas"] = new_array<double>({n, NM}, &r.qd_meas);
    }
    arrays["gaze_point"] = new_array<double>({n, 3}, &r.gaze_point);
    arrays["gaze_errors"] = new_array<double>({n, E}, &r.gaze_error);
    arrays["face_error"] = new_array<double>({n}, &r.face_error);
    if (E == 2) {
      arrays["fixation"] = new_array<double>({n, 3}, &r.fixation);
      arrays["fixation_error"] = new_array<double>({n}, &r.fixation_error);
    }
    if (moving_base) {
      arrays["torso"] = new_array<double>({n, 3}, &r.base_q);
      arrays["torso_v"] = new_array<double>({n, 3}, &r.base_v);
      arrays["torso_a"] = new_array<double>({n, 3}, &r.base_a);
      arrays["side_tilt_world"] = new_array<double>({n}, &r.side_tilt_world);
    }
    arrays["ik_status"] = new_array<std::uint8_t>({n}, &r.ik_status);
    arrays["tau_saturated"] = new_array<std::uint8_t>({n}, &r.tau_saturated);
    arrays["at_limit"] = new_array<std::uint8_t>({n}, &r.at_limit);
    arrays["motion_done"] = new_array<std::uint8_t>({n}, &r.motion_done);
    arrays["measurement_ok"] = new_array<std::uint8_t>({n}, &r.measurement_ok);
  }
};

gazectl::sim::LoopOptions loop_options(bool torques, bool compensate, bool base_dynamics, bool reuse) {
  gazectl::sim::LoopOptions o;
  o.torques = torques;
  o.compensate = compensate;
  o.base_dynamics = base_dynamics;
  o.reuse_terms = reuse;
  return o;
}

template <int NM>
void check_initial(const Tree& t, const Eigen::Matrix<double, NM, 1>& q0, const Eigen::Matrix<double, NM, 1>& qd0) {
  for (int i = 0; i < NM; ++i) {
    const auto& j = t.joints[static_cast<size_t>(t.base_joints + i)];
    if (!(q0[i] >= j.lower && q0[i] <= j.upper))
      throw std::invalid_argument("q0[" + std::to_string(i) + "] (" + j.name + ") = " + std::to_string(q0[i]) +
                                  " rad lies outside the joint limits [" + std::to_string(j.lower) + ", " +
                                  std::to_string(j.upper) + "] rad");
    if (!std::isfinite(qd0[i]))
      throw std::invalid_argument("qd0[" + std::to_string(i) + "] (" + j.name + ") must be finite [rad/s]");
  }
}

// A run against the Pinocchio plant of `plant_head` (the controller's head, or another one: a plant
// the controller does not know). NB = 0 fixed base, 3 iCub's torso.
template <class C, int NB>
nb::tuple run_rigid_impl(C& ctl_py, const typename C::Head& plant_head, const InN3& targets, bool directions,
                         const Vec& q0v, const Vec& qd0v, bool gravity, bool joint_limits, int substeps, int order,
                         const Track* track, bool compensate, bool base_dynamics, bool same_model,
                         const nb::object& hook, bool scheduled) {
  constexpr int NM = C::NM;
  using MV = Eigen::Matrix<double, NM, 1>;
  const MV q0 = fixed<NM>(q0v, "q0"), qd0 = fixed<NM>(qd0v, "qd0");
  const size_t n = targets.shape(0);
  if (n < 1) throw std::invalid_argument("targets must have at least one row");
  Tree t_plant = gazectl::sim::head_tree(plant_head), t_model = gazectl::sim::head_tree(ctl_py.head());
  if (NB > 0) {
    const gazectl::sim::TorsoChain chain;
    t_plant = gazectl::sim::with_torso(t_plant, chain);
    t_model = gazectl::sim::with_torso(t_model, chain);
    const long per = gazectl::sim::track_rows_per_step(order);
    if (!track || track->view.rows != per * substeps * static_cast<long>(n - 1) + 1)
      throw std::invalid_argument("torso track must have " + std::to_string(per) + " * substeps * (N - 1) + 1 rows (order " +
                                  std::to_string(order) + ")");
  }
  check_initial<NM>(t_plant, q0, qd0);
  gazectl::sim::PlantOptions po;
  po.gravity = gravity;
  po.joint_limits = joint_limits;
  po.substeps = substeps;
  po.order = order;
  gazectl::sim::RigidBodyPlant<NM, NB> plant(t_plant, po, track ? &track->view : nullptr);
  gazectl::sim::RigidBodyDynamics<NM, NB> model(t_model, gravity);
  plant.reset(q0, qd0);
  Rec<C> rec(n, NB > 0, false);
  std::vector<gazectl::sim::Event> events;
  gazectl::sim::Timing timing;
  C ctl = ctl_py;
  {
    typename C::Measurement m0;
    m0.q = q0;
    m0.qd = qd0;
    ctl.set_state(m0);
  }
  const gazectl::sim::Schedule s{scheduled ? targets.data() : nullptr, static_cast<long>(n), directions};
  const auto opt = loop_options(true, compensate, base_dynamics, same_model);
  run_loop<true>(ctl, plant, model, s, rec.r, opt, &events, &timing, hook);
  ctl_py = ctl;
  return nb::make_tuple(rec.arrays, events_out(events), timing_out(timing));
}

// A plant written in Python: reset/read/write/advance/truth (see gazectl.sim.Plant). NB = 3: a plant
// on iCub's moving torso, which also reports the base: read_base() (what the controller measures:
// the torso encoders / IMU, delayed like the joints if the plant delays them) and truth_base() (the
// true torso state, for the record), each (q [rad], v [rad/s], a [rad/s^2]) of pitch, roll, yaw.
template <int NM, int NB = 0>
struct PyPlant {
  static constexpr int kMotors = NM;
  static constexpr int kBaseJoints = NB;
  static constexpr bool kExactSensing = false;
  using MV = Eigen::Matrix<double, NM, 1>;
  using MM = Eigen::Matrix<double, NM, NM>;
  nb::object obj;
  std::string mode;  // "torque", "position" or "velocity"
  Eigen::Matrix<double, NM, 1> lower, upper;

  static void pair(const nb::object& r, MV* q, MV* qd, const char* what) {
    nb::tuple t = nb::cast<nb::tuple>(r);
    if (t.size() != 2) throw std::invalid_argument(std::string("plant.") + what + "() must return (q, qd)");
    *q = fixed<NM>(nb::cast<Vec>(t[0]), what);
    *qd = fixed<NM>(nb::cast<Vec>(t[1]), what);
  }
  static void base3(const nb::object& r, TorsoState* s, const char* what) {
    nb::tuple t = nb::cast<nb::tuple>(r);
    if (t.size() != 3)
      throw std::invalid_argument(std::string("plant.") + what + "() must return the torso's (q, v, a), 3 numbers each");
    s->q = fixed<3>(nb::cast<Vec>(t[0]), what);
    s->v = fixed<3>(nb::cast<Vec>(t[1]), what);
    s->a = fixed<3>(nb::cast<Vec>(t[2]), what);
  }
  void read(MV* q, MV* qd, TorsoState* base) {
    pair(obj.attr("read")(), q, qd, "read");
    if constexpr (NB > 0)
      base3(obj.attr("read_base")(), base, "read_base");
    else
      *base = TorsoState{};
  }
  void truth(MV* q, MV* qd, TorsoState* base) {
    pair(obj.attr("truth")(), q, qd, "truth");
    if constexpr (NB > 0)
      base3(obj.attr("truth_base")(), base, "truth_base");
    else
      *base = TorsoState{};
  }
  void write(const gazectl::sim::PlantCommand<NM>& u) {
    if (mode == "torque")
      obj.attr("write")(Vec(u.tau));
    else if (mode == "position")
      obj.attr("write")(Vec(u.q_ref), Vec(u.qd_ref));
    else
      obj.attr("write")(Vec(u.qd_cmd));  // the velocity command: qd_ref + kp (q_ref - q), not qd_ref alone
  }
  void advance(double dt, const MM*, const MV*) { obj.attr("advance")(dt); }
  std::uint8_t at_limit(const MV& q) const noexcept { return gazectl::sim::joints_at_limit<NM>(q, lower, upper); }
};

// NB = 0: a fixed base; 3: the plant reports iCub's torso (PyPlant), the controller's model has it.
template <class C, int NB>
nb::tuple run_python_impl(C& ctl_py, nb::object plant_obj, const InN3& targets, bool directions, bool gravity,
                          bool compensate, bool base_dynamics, const nb::object& hook, bool scheduled) {
  constexpr int NM = C::NM;
  const size_t n = targets.shape(0);
  if (n < 1) throw std::invalid_argument("targets must have at least one row");
  PyPlant<NM, NB> plant;
  plant.obj = plant_obj;
  plant.mode = nb::cast<std::string>(plant_obj.attr("command_mode"));
  if (plant.mode != "torque" && plant.mode != "position" && plant.mode != "velocity")
    throw std::invalid_argument("plant.command_mode must be 'torque', 'position' or 'velocity', got '" + plant.mode + "'");
  Tree t_model = gazectl::sim::head_tree(ctl_py.head());
  for (int i = 0; i < NM; ++i) {
    plant.lower[i] = t_model.joints[static_cast<size_t>(i)].lower;
    plant.upper[i] = t_model.joints[static_cast<size_t>(i)].upper;
  }
  if (NB > 0) t_model = gazectl::sim::with_torso(t_model, gazectl::sim::TorsoChain());
  gazectl::sim::RigidBodyDynamics<NM, NB> model(t_model, gravity);
  Rec<C> rec(n, NB > 0, true);
  std::vector<gazectl::sim::Event> events;
  gazectl::sim::Timing timing;
  C ctl = ctl_py;
  const gazectl::sim::Schedule s{scheduled ? targets.data() : nullptr, static_cast<long>(n), directions};
  run_loop<false>(ctl, plant, model, s, rec.r, loop_options(plant.mode == "torque", compensate, base_dynamics, false),
                  &events, &timing, hook);
  ctl_py = ctl;
  return nb::make_tuple(rec.arrays, events_out(events), timing_out(timing));
}

#if defined(GAZECTL_WITH_MUJOCO)
// ---- the C++ MuJoCo plant (sim/mujoco_plant.hpp) -------------------------------------------------
// MuJoCo's functions come from the library the `mujoco` Python package ships, loaded at run time
// (mujoco_load(path), once per process; gazectl.sim.mujoco_cpp does it after checking versions):
// _sim links nothing of MuJoCo and imports without it.
std::mutex g_mujoco_mutex;
std::optional<gazectl::sim::MujocoApi> g_mujoco;

const gazectl::sim::MujocoApi& mujoco_api() {
  std::lock_guard<std::mutex> lock(g_mujoco_mutex);
  if (!g_mujoco) throw std::runtime_error("MuJoCo's library is not loaded: call _sim.mujoco_load(path) first");
  return *g_mujoco;
}

using SourceArray = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

// A noise stream refilled by a Python callable source(n) -> (n,) float64 (e.g. a numpy Generator's
// standard_normal), called with the GIL (taken if the loop released it). None: no stream.
gazectl::sim::NormalStream stream_of(const nb::object& source, int block) {
  if (source.is_none()) return gazectl::sim::NormalStream();
  if (!PyCallable_Check(source.ptr())) throw nb::type_error("a noise source must be a callable source(n) or None");
  auto holder = std::make_shared<nb::object>(source);
  return gazectl::sim::NormalStream(
      [holder](double* out, int n) {
        nb::gil_scoped_acquire acquire;
        nb::object r = (*holder)(n);
        SourceArray a = nb::cast<SourceArray>(r);
        if (a.shape(0) != static_cast<size_t>(n))
          throw std::runtime_error("a noise source returned " + std::to_string(a.shape(0)) + " draws, asked for " +
                                   std::to_string(n));
        std::copy(a.data(), a.data() + n, out);
      },
      block);
}

gazectl::sim::MujocoActuator actuator_of(const std::string& a) {
  if (a == "torque") return gazectl::sim::MujocoActuator::Torque;
  if (a == "position") return gazectl::sim::MujocoActuator::Position;
  if (a == "velocity") return gazectl::sim::MujocoActuator::Velocity;
  throw std::invalid_argument("actuator must be 'torque', 'position' or 'velocity', got '" + a + "'");
}

using Array1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

nb::tuple torso_out(const TorsoState& s) { return nb::make_tuple(Vec(s.q), Vec(s.v), Vec(s.a)); }

// The prescribed torso motion (gazectl.heads.torso.TorsoMotion) as the C++ plant evaluates it:
// the sways as (joint, amplitude [rad], frequency [Hz], phase [rad], offset [rad]) and the recorded
// part's cubic spline, its breakpoints x (N) and coefficients c (4, N - 1, 3), flattened (SciPy's
// CubicSpline .x and .c), `end` the recording's last time [s]; x, c None: no recording.
gazectl::sim::TorsoPath torso_path_of(const std::vector<std::tuple<int, double, double, double, double>>& sways,
                                      std::optional<Array1> x, std::optional<Array1> c, double end) {
  gazectl::sim::TorsoPath path;
  for (const auto& [joint, amplitude, frequency, phase, offset] : sways)
    path.sways.push_back(gazectl::sim::TorsoSway{joint, amplitude, frequency, phase, offset});
  if (x.has_value() != c.has_value()) throw std::invalid_argument("torso path: give both the spline's x and c, or neither");
  if (x) {
    path.x.assign(x->data(), x->data() + x->shape(0));
    path.c.assign(c->data(), c->data() + c->shape(0));
    path.end = end;
  }
  path.check();
  return path;
}

// What the C++ MuJoCo plants (sim/mujoco_plant.hpp, sim/mujoco_pan_tilt.hpp) bind alike: the
// truth, the torque and velocity commands, the clock, the limits, the divergence.
template <int N, class P>
void bind_plant_common(nb::class_<P>& cls) {
  using MV = Eigen::Matrix<double, N, 1>;
  cls.def("truth",
          [](const P& p) {
            MV q, qd;
            TorsoState b;
            p.truth(&q, &qd, &b);
            return nb::make_tuple(Vec(q), Vec(qd));
          })
      .def("write_torque", [](P& p, const Vec& u) { p.write_torque(fixed<N>(u, "u")); }, "u"_a)
      .def("write_velocity", [](P& p, const Vec& qd_ref) { p.write_velocity(fixed<N>(qd_ref, "qd_ref")); }, "qd_ref"_a)
      .def("advance", [](P& p, double dt) { p.advance(dt); }, "dt"_a)
      .def("mass_diagonal", [](const P& p) { return Vec(p.mass_diagonal()); })
      .def_prop_ro("time", &P::time)
      .def_prop_ro("timestep", &P::timestep)
      .def_prop_ro("steps_taken", &P::steps_taken)
      .def_prop_ro("lower", [](const P& p) { return Vec(p.lower()); })
      .def_prop_ro("upper", [](const P& p) { return Vec(p.upper()); })
      .def_prop_ro("divergence", [](const P& p) -> std::optional<std::string> {
        if (!p.diverged()) return std::nullopt;
        return p.divergence();
      });
}

template <int NM, int NB>
void bind_mujoco_plant(nb::module_& m, const char* name) {
  using P = gazectl::sim::MujocoPlant<NM, NB>;
  using MV = Eigen::Matrix<double, NM, 1>;
  nb::class_<P> cls(m, name);
  cls.def("__init__",
           [](P* self, const std::string& mjcf, const std::string& actuator, const nb::dict& imp, const Vec& kp,
              const Vec& kv, const Vec& ki, const Vec& velocity_limit, double divergence_speed,
              const std::vector<std::string>& joint_names, nb::object meas, nb::object torque, nb::object jitter,
              int block, double torso_armature, std::optional<gazectl::sim::TorsoPath> torso) {
             gazectl::sim::MujocoPlantConfig<NM> c;
             c.torso_armature = torso_armature;
             c.torso = torso;
             c.mjcf = mjcf;
             c.actuator = actuator_of(actuator);
             auto num = [&](const char* key, double dflt) {
               return imp.contains(key) ? nb::cast<double>(imp[key]) : dflt;
             };
             auto integer = [&](const char* key) { return imp.contains(key) ? nb::cast<long>(imp[key]) : 0L; };
             c.imp.gear = num("gear", 1.0);
             c.imp.encoder_counts = integer("encoder_counts");
             c.imp.delay = num("delay", 0.0);
             c.imp.delay_ticks = integer("delay_ticks");
             c.imp.q_noise = num("q_noise", 0.0);
             c.imp.qd_noise = num("qd_noise", 0.0);
             c.imp.torque_noise = num("torque_noise", 0.0);
             c.imp.jitter = num("jitter", 0.0);
             c.imp.velocity_sensor = integer("velocity_sensor") != 0;
             c.imp.servo_rate = num("servo_rate", 0.0);
             c.imp.motor_speed = num("motor_speed", 0.0);
             c.kp = fixed<NM>(kp, "kp");
             c.kv = fixed<NM>(kv, "kv");
             c.ki = fixed<NM>(ki, "ki");
             c.velocity_limit = fixed<NM>(velocity_limit, "velocity_limit");
             c.divergence_speed = divergence_speed;
             c.joint_names = joint_names;
             new (self) P(mujoco_api(), std::move(c), stream_of(meas, block), stream_of(torque, block),
                          stream_of(jitter, block));
           },
           "mjcf"_a, "actuator"_a, "imperfections"_a, "kp"_a, "kv"_a, "ki"_a, "velocity_limit"_a, "divergence_speed"_a,
           "joint_names"_a, "meas_source"_a = nb::none(), "torque_source"_a = nb::none(),
           "jitter_source"_a = nb::none(), "block"_a = 4096, "torso_armature"_a = 0.0,
           "torso"_a = nb::none())
      .def("reset",
           [](P& p, const Vec& q0, std::optional<Vec> qd0) {
             p.reset(fixed<NM>(q0, "q0"), qd0 ? fixed<NM>(*qd0, "qd0") : MV::Zero().eval());
           },
           "q0"_a, "qd0"_a = nb::none())
      .def("read",
           [](const P& p) {
             MV q, qd;
             TorsoState b;
             p.read(&q, &qd, &b);
             return nb::make_tuple(Vec(q), Vec(qd));
           })
      .def("write_position",
           [](P& p, const Vec& q_ref, std::optional<Vec> qd_ref) {
             p.write_position(fixed<NM>(q_ref, "q_ref"), qd_ref ? fixed<NM>(*qd_ref, "qd_ref") : MV::Zero().eval());
           },
           "q_ref"_a, "qd_ref"_a = nb::none())
      .def_prop_ro("effort_limit", [](const P& p) { return Vec(p.effort_limit()); });
  bind_plant_common<NM>(cls);
  if constexpr (NB > 0) {
    cls.def("set_torso", &P::set_torso, "path"_a)
        .def("clear_torso", &P::clear_torso)
        .def("read_base",
             [](const P& p) {
               MV q, qd;
               TorsoState b;
               p.read(&q, &qd, &b);
               return torso_out(b);
             })
        .def("truth_base",
             [](const P& p) {
               MV q, qd;
               TorsoState b;
               p.truth(&q, &qd, &b);
               return torso_out(b);
             })
        .def("torso_state", [](const P& p, double t) { return torso_out(p.torso_state(t)); }, "t"_a);
  }
}

// The pan-tilt head's MuJoCo plant (sim/mujoco_pan_tilt.hpp); gazectl.sim.mujoco_cpp wraps it.
void bind_pan_tilt_plant(nb::module_& m) {
  using P = gazectl::sim::PanTiltMujocoPlant;
  nb::class_<P> cls(m, "PanTiltMujocoPlant");
  cls.def("__init__",
           [](P* self, const std::string& mjcf, const std::string& actuator, const Vec& effort_limit,
              const Vec& velocity_limit, double divergence_speed, const std::vector<std::string>& joint_names) {
             gazectl::sim::PanTiltMujocoConfig c;
             c.mjcf = mjcf;
             c.actuator = actuator_of(actuator);
             c.effort_limit = fixed<2>(effort_limit, "effort_limit");
             c.velocity_limit = fixed<2>(velocity_limit, "velocity_limit");
             c.divergence_speed = divergence_speed;
             if (joint_names.size() != 2) throw std::invalid_argument("PanTiltMujocoPlant: 2 joint names needed");
             c.joint_names = {joint_names[0], joint_names[1]};
             new (self) P(mujoco_api(), std::move(c));
           },
           "mjcf"_a, "actuator"_a, "effort_limit"_a, "velocity_limit"_a, "divergence_speed"_a, "joint_names"_a)
      .def("set_gains",
           [](P& p, const Vec& kp, const Vec& kv, const Vec& ki) {
             p.set_gains(fixed<2>(kp, "kp"), fixed<2>(kv, "kv"), fixed<2>(ki, "ki"));
           },
           "kp"_a, "kv"_a, "ki"_a)
      .def("reset", [](P& p, const Vec& q0, const Vec& qd0) { p.reset(fixed<2>(q0, "q0"), fixed<2>(qd0, "qd0")); },
           "q0"_a, "qd0"_a)
      .def("write_position",
           [](P& p, const Vec& q_ref, const Vec& qd_ref) { p.write_position(fixed<2>(q_ref, "q_ref"), fixed<2>(qd_ref, "qd_ref")); },
           "q_ref"_a, "qd_ref"_a);
  bind_plant_common<2>(cls);
}

// A plant on iCub's torso that the loop sees on a fixed base (a run without a torso motion, the
// torso held at zero: the loop of a Python plant does not ask such a plant for its base either).
template <class P>
struct FixedBaseView {
  static constexpr int kMotors = P::kMotors;
  static constexpr int kBaseJoints = 0;
  static constexpr bool kExactSensing = P::kExactSensing;
  using MV = typename P::MotorVector;
  using MM = typename P::MotorMatrix;
  P& p;
  void read(MV* q, MV* qd, TorsoState* base) {
    p.read(q, qd, base);
    *base = TorsoState{};
  }
  void truth(MV* q, MV* qd, TorsoState* base) {
    p.truth(q, qd, base);
    *base = TorsoState{};
  }
  void write(const gazectl::sim::PlantCommand<kMotors>& u) { p.write(u); }
  void advance(double dt, const MM* M, const MV* b) { p.advance(dt, M, b); }
  std::uint8_t at_limit(const MV& q) const noexcept { return p.at_limit(q); }
  void set_limit_band(const MV& lower, const MV& upper) noexcept { p.set_limit_band(lower, upper); }
  const auto& config() const noexcept { return p.config(); }
};

// The closed loop on the C++ MuJoCo plant: no Python between the ticks (the GIL released; taken
// only for a hook and to refill a noise stream). The plant is used as it is (reset it first). On
// iCub's torso with `moving`: the controller gets the base the plant measures (compensate,
// base_dynamics as SimConfig's), its model has the torso; without: a fixed base (FixedBaseView).
template <class C, class P>
nb::tuple run_mujoco_impl(C& ctl_py, P& plant, const InN3& targets, bool directions, bool gravity,
                          const nb::object& hook, bool scheduled, bool moving, bool compensate, bool base_dynamics) {
  constexpr int NM = C::NM;
  constexpr int NB = P::kBaseJoints;
  if constexpr (NB > 0) {
    if (!moving) {
      FixedBaseView<P> view{plant};
      return run_mujoco_impl<C>(ctl_py, view, targets, directions, gravity, hook, scheduled, false, true, true);
    }
  } else if (moving) {
    throw std::invalid_argument("run_mujoco: a moving base needs the plant built on iCub's torso");
  }
  const size_t n = targets.shape(0);
  if (n < 1) throw std::invalid_argument("targets must have at least one row");
  Tree t_model = gazectl::sim::head_tree(ctl_py.head());
  Eigen::Matrix<double, NM, 1> lower, upper;  // at_limit: the controller's limits, as for a Python plant
  for (int i = 0; i < NM; ++i) {
    lower[i] = t_model.joints[static_cast<size_t>(i)].lower;
    upper[i] = t_model.joints[static_cast<size_t>(i)].upper;
  }
  plant.set_limit_band(lower, upper);
  const bool torques = plant.config().actuator == gazectl::sim::MujocoActuator::Torque;
  if (NB > 0) t_model = gazectl::sim::with_torso(t_model, gazectl::sim::TorsoChain());
  gazectl::sim::RigidBodyDynamics<NM, NB> model(t_model, gravity);
  Rec<C> rec(n, NB > 0, true);
  std::vector<gazectl::sim::Event> events;
  gazectl::sim::Timing timing;
  C ctl = ctl_py;
  const gazectl::sim::Schedule s{scheduled ? targets.data() : nullptr, static_cast<long>(n), directions};
  run_loop<true>(ctl, plant, model, s, rec.r, loop_options(torques, compensate, base_dynamics, false), &events, &timing,
                 hook);
  ctl_py = ctl;
  return nb::make_tuple(rec.arrays, events_out(events), timing_out(timing));
}
// run_mujoco for controller C on the C++ MuJoCo plant P (an overload per plant type).
template <class C, class P>
void def_run_mujoco(nb::module_& m) {
  m.def("run_mujoco",
        [](C& ctl, P& plant, const InN3& targets, bool directions, bool gravity, nb::object hook, bool scheduled,
           bool moving_base, bool compensate, bool base_dynamics) {
          if (!scheduled && hook.is_none()) throw std::invalid_argument("a run without a schedule needs a hook");
          return run_mujoco_impl<C>(ctl, plant, targets, directions, gravity, hook, scheduled, moving_base, compensate,
                                    base_dynamics);
        },
        "controller"_a, "plant"_a, "targets"_a, "directions"_a, "gravity"_a, "hook"_a = nb::none(),
        "scheduled"_a = true, "moving_base"_a = false, "compensate"_a = true, "base_dynamics"_a = true);
}
#endif

template <class C>
void bind_runs(nb::module_& m) {
  m.def("run_rigid",
        [](C& ctl, const typename C::Head& plant_head, const InN3& targets, bool directions, const Vec& q0, const Vec& qd0,
           bool gravity, bool joint_limits, int substeps, std::optional<InN3> tq, std::optional<InN3> tv,
           std::optional<InN3> ta, bool compensate, bool base_dynamics, bool same_model, nb::object hook,
           bool scheduled, int order) {
          if (!scheduled && hook.is_none()) throw std::invalid_argument("a run without a schedule needs a hook");
          if (substeps < 1) throw std::invalid_argument("substeps must be an integer >= 1, got " + std::to_string(substeps));
          if (tq) {  // (the plant checks the order)
            if (!tv || !ta) throw std::invalid_argument("torso needs q, v and a");
            const Track track(*tq, *tv, *ta);
            return run_rigid_impl<C, 3>(ctl, plant_head, targets, directions, q0, qd0, gravity, joint_limits, substeps,
                                        order, &track, compensate, base_dynamics, same_model, hook, scheduled);
          }
          return run_rigid_impl<C, 0>(ctl, plant_head, targets, directions, q0, qd0, gravity, joint_limits, substeps,
                                      order, nullptr, compensate, base_dynamics, same_model, hook, scheduled);
        },
        "controller"_a, "plant_head"_a, "targets"_a, "directions"_a, "q0"_a, "qd0"_a, "gravity"_a, "joint_limits"_a,
        "substeps"_a, "torso_q"_a = nb::none(), "torso_v"_a = nb::none(), "torso_a"_a = nb::none(), "compensate"_a = true,
        "base_dynamics"_a = true, "same_model"_a = true, "hook"_a = nb::none(), "scheduled"_a = true, "order"_a = 4);
  m.def("run_python",
        [](C& ctl, nb::object plant, const InN3& targets, bool directions, bool gravity, nb::object hook,
           bool scheduled, bool moving_base, bool compensate, bool base_dynamics) {
          if (!scheduled && hook.is_none()) throw std::invalid_argument("a run without a schedule needs a hook");
          if (moving_base)
            return run_python_impl<C, 3>(ctl, plant, targets, directions, gravity, compensate, base_dynamics, hook,
                                         scheduled);
          return run_python_impl<C, 0>(ctl, plant, targets, directions, gravity, true, true, hook, scheduled);
        },
        "controller"_a, "plant"_a, "targets"_a, "directions"_a, "gravity"_a, "hook"_a = nb::none(),
        "scheduled"_a = true, "moving_base"_a = false, "compensate"_a = true, "base_dynamics"_a = true);
#if defined(GAZECTL_WITH_MUJOCO)
  if constexpr (C::NM == 5 || C::NM == 6) {
    def_run_mujoco<C, gazectl::sim::MujocoPlant<C::NM>>(m);
  }
  if constexpr (C::NM == 2) {  // a pan-tilt head
    def_run_mujoco<C, gazectl::sim::PanTiltMujocoPlant>(m);
  }
  if constexpr (C::NM == 5) {  // the one-eye head on iCub's torso
    def_run_mujoco<C, gazectl::sim::MujocoPlant<C::NM, 3>>(m);
  }
#endif
}

// Dynamics of a head's tree (motor coordinates), with an optional torso state.
template <class Head, int NM>
void bind_dynamics(nb::module_& m) {
  using MV = Eigen::Matrix<double, NM, 1>;
  m.def("terms",
        [](const Head& h, const Vec& q, const Vec& qd, bool gravity, std::optional<Vec> tq, std::optional<Vec> tv,
           std::optional<Vec> ta) {
          Eigen::Matrix<double, NM, NM> M;
          MV b;
          if (tq) {
            gazectl::sim::RigidBodyDynamics<NM, 3> d(gazectl::sim::with_torso(gazectl::sim::head_tree(h), {}), gravity);
            d.terms(fixed<NM>(q, "q"), fixed<NM>(qd, "qd"), base_state(tq, tv, ta), &M, &b);
          } else {
            gazectl::sim::RigidBodyDynamics<NM, 0> d(gazectl::sim::head_tree(h), gravity);
            d.terms(fixed<NM>(q, "q"), fixed<NM>(qd, "qd"), TorsoState{}, &M, &b);
          }
          return nb::make_tuple(Mat(M), Vec(b));
        },
        "head"_a, "q"_a, "qd"_a, "gravity"_a = true, "torso_q"_a = nb::none(), "torso_v"_a = nb::none(),
        "torso_a"_a = nb::none());
  m.def("forward",
        [](const Head& h, const Vec& q, const Vec& qd, const Vec& tau, bool gravity, std::optional<Vec> tq,
           std::optional<Vec> tv, std::optional<Vec> ta) -> nb::object {
          if (tq) {
            gazectl::sim::RigidBodyDynamics<NM, 3> d(gazectl::sim::with_torso(gazectl::sim::head_tree(h), {}), gravity);
            return nb::cast(Vec(d.forward(fixed<NM>(q, "q"), fixed<NM>(qd, "qd"), base_state(tq, tv, ta), fixed<NM>(tau, "tau"))));
          }
          gazectl::sim::RigidBodyDynamics<NM, 0> d(gazectl::sim::head_tree(h), gravity);
          const MV a = d.forward(fixed<NM>(q, "q"), fixed<NM>(qd, "qd"), TorsoState{}, fixed<NM>(tau, "tau"));
          const MV a_aba = d.forward_aba(fixed<NM>(q, "q"), fixed<NM>(qd, "qd"), fixed<NM>(tau, "tau"));
          return nb::make_tuple(Vec(a), Vec(a_aba));
        },
        "head"_a, "q"_a, "qd"_a, "tau"_a, "gravity"_a = true, "torso_q"_a = nb::none(), "torso_v"_a = nb::none(),
        "torso_a"_a = nb::none());
  // The plant alone under a constant torque (open loop): (ticks, NM) q and qd.
  m.def("rollout",
        [](const Head& h, const Vec& q0, const Vec& qd0, const Vec& tau, double rate, int substeps, long ticks,
           bool gravity, bool joint_limits, int order) {
          if (!(rate > 0.0) || substeps < 1 || ticks < 1)
            throw std::invalid_argument("rollout: rate > 0, substeps >= 1, ticks >= 1");  // (the plant checks the order)
          gazectl::sim::PlantOptions po;
          po.gravity = gravity;
          po.joint_limits = joint_limits;
          po.substeps = substeps;
          po.order = order;
          gazectl::sim::RigidBodyPlant<NM, 0> p(gazectl::sim::head_tree(h), po);
          p.reset(fixed<NM>(q0, "q0"), fixed<NM>(qd0, "qd0"));
          p.write(fixed<NM>(tau, "tau"));
          Mat Q(ticks, NM), QD(ticks, NM);
          MV q, qd;
          TorsoState b;
          for (long k = 0; k < ticks; ++k) {
            p.truth(&q, &qd, &b);
            Q.row(k) = q.transpose();
            QD.row(k) = qd.transpose();
            if (k + 1 < ticks) p.advance(1.0 / rate);
          }
          return nb::make_tuple(Q, QD);
        },
        "head"_a, "q0"_a, "qd0"_a, "tau"_a, "rate"_a, "substeps"_a, "ticks"_a, "gravity"_a, "joint_limits"_a,
        "order"_a = 4);
  // The tree the plants and the controller's model are built from.
  m.def("tree", [](const Head& h, bool torso) { return gazectl_py::tree_dict(gazectl_py::head_tree_of(h, torso)); },
        "head"_a, "torso"_a = false);
  m.def("model_info", [](const Head& h, bool gravity, bool torso) {
    Tree t = gazectl::sim::head_tree(h);
    if (torso) t = gazectl::sim::with_torso(t, {});
    const gazectl::sim::Model pm = gazectl::sim::to_pinocchio(t, gravity);
    nb::dict d;
    d["nq"] = pm.nq;
    d["nv"] = pm.nv;
    d["njoints"] = pm.njoints;
    nb::list names, shortnames, frames, masses;
    for (int i = 0; i < pm.njoints; ++i) {
      names.append(pm.names[static_cast<size_t>(i)]);
      shortnames.append(pm.joints[static_cast<size_t>(i)].shortname());
      masses.append(pm.inertias[static_cast<size_t>(i)].mass());
    }
    for (const auto& f : pm.frames) frames.append(nb::make_tuple(f.name, static_cast<int>(f.parentJoint)));
    d["names"] = names;
    d["joint_types"] = shortnames;
    d["frames"] = frames;
    d["masses"] = masses;
    d["lowerPositionLimit"] = Vec(pm.lowerPositionLimit);
    d["upperPositionLimit"] = Vec(pm.upperPositionLimit);
    d["lowerVelocityLimit"] = Vec(pm.lowerVelocityLimit);
    d["upperVelocityLimit"] = Vec(pm.upperVelocityLimit);
    d["lowerEffortLimit"] = Vec(pm.lowerEffortLimit);
    d["upperEffortLimit"] = Vec(pm.upperEffortLimit);
    d["gravity"] = Eigen::Matrix<double, 6, 1>(pm.gravity.toVector());
    return d;
  }, "head"_a, "gravity"_a = true, "torso"_a = false);
}

}  // namespace

NB_MODULE(_sim, m) {
  m.doc() = "gazectl simulator (bindings only; use gazectl.sim)";
  m.attr("GRAVITY") = gazectl::sim::kGravity;
  nb::module_::import_("gazectl._core");  // the controller and head types
#if defined(GAZECTL_WITH_MUJOCO)
  // The MuJoCo version of the headers the C++ plant was compiled against ("4.2.0"); None: not built.
  m.attr("MUJOCO_HEADER_VERSION") = gazectl::sim::mujoco_version_text(mjVERSION_HEADER);
  nb::class_<gazectl::sim::TorsoPath>(m, "TorsoPath")
      .def("__init__",
           [](gazectl::sim::TorsoPath* self, const std::vector<std::tuple<int, double, double, double, double>>& sways,
              std::optional<Array1> x, std::optional<Array1> c, double end) {
             new (self) gazectl::sim::TorsoPath(torso_path_of(sways, x, c, end));
           },
           "sways"_a, "x"_a = nb::none(), "c"_a = nb::none(), "end"_a = 0.0)
      .def("at", [](const gazectl::sim::TorsoPath& p, double t) { return torso_out(p.at(t)); }, "t"_a,
           "(theta [rad], theta_dot [rad/s], theta_ddot [rad/s^2]) at t [s].");
  bind_mujoco_plant<5, 0>(m, "MujocoPlant5");
  bind_mujoco_plant<6, 0>(m, "MujocoPlant6");
  bind_mujoco_plant<5, 3>(m, "MujocoPlant5Torso");
  bind_pan_tilt_plant(m);
  m.def("mujoco_load",
        [](const std::string& path) {
          std::lock_guard<std::mutex> lock(g_mujoco_mutex);
          if (!g_mujoco) g_mujoco = gazectl::sim::MujocoApi::open(path);
          return gazectl::sim::mujoco_version_text(g_mujoco->version());
        },
        "path"_a,
        "Loads MuJoCo's library (once per process; refused unless its version is MUJOCO_HEADER_VERSION); returns "
        "its version.");
  m.def("mujoco_probe",
        [](const std::string& path) { return gazectl::sim::mujoco_version_text(gazectl::sim::MujocoApi::open(path).version()); },
        "path"_a, "Loads the library at path as mujoco_load would, without keeping it for the plants; returns its version.");
  m.def("mujoco_loaded", []() {
    std::lock_guard<std::mutex> lock(g_mujoco_mutex);
    return g_mujoco.has_value();
  });
#else
  m.attr("MUJOCO_HEADER_VERSION") = nb::none();
#endif
  bind_runs<MonoGazeController>(m);
  bind_runs<StereoGazeController>(m);
  bind_runs<PanTiltGazeController>(m);
  bind_dynamics<HeadModel, 5>(m);
  bind_dynamics<StereoHead, 6>(m);
  bind_dynamics<PanTiltHead, 2>(m);
  m.def("format_csv_rows",
        [](nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu> floats,
           nb::ndarray<const std::int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu> ints) {
          const long rows = static_cast<long>(floats.shape(0));
          if (static_cast<long>(ints.shape(0)) != rows)
            throw std::invalid_argument("floats and ints must have the same number of rows, got " +
                                        std::to_string(rows) + " and " + std::to_string(ints.shape(0)));
          const long nf = static_cast<long>(floats.shape(1)), ni = static_cast<long>(ints.shape(1));
          std::string out;
          {
            nb::gil_scoped_release release;
            out.reserve(static_cast<std::size_t>(rows) * static_cast<std::size_t>(24 * nf + 4 * ni + 1));
            gazectl::sim::append_csv_rows(floats.data(), nf, ints.data(), ni, rows, &out);
          }
          return nb::bytes(out.data(), out.size());
        },
        "floats"_a, "ints"_a,
        "The CSV rows of a float block (%.17g) and an int block (%d), comma separated (see src/sim/csv.hpp).");
  m.def("torso_base_pose", [](const Vec& th) {
    const gazectl::sim::TorsoChain chain;
    return Eigen::Matrix4d(chain.world_base(fixed<3>(th, "theta")).matrix());
  }, "theta"_a);
}
