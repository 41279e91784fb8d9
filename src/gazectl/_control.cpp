// Python bindings of the gaze controller (include/gazectl/controller.hpp), part of gazectl._core.
// Bindings only. One template binds every head shape: MonoGazeController (one eye, 5 joints) and
// StereoGazeController (both eyes, 6), PanTiltGazeController (a pan-tilt head, 2). The public
// Python API is gazectl.control.GazeController.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <optional>
#include <string>

#include "gazectl/controller.hpp"
#include "gazectl/pan_tilt_controller.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using gazectl::Eye;
using gazectl::Transform;
using gazectl::Vec3;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

Eye eye_of(const std::string& e) {
  if (e == "camera") return Eye::Right;  // a pan-tilt head's one camera (gazectl.control maps the names per head)
  if (e == "right") return Eye::Right;
  if (e == "left") return Eye::Left;
  throw std::invalid_argument("GazeController: invalid eye = '" + e + "'; allowed: 'right' or 'left'");
}

template <int N>
Eigen::Matrix<double, N, 1> fixed(const Vec& v, const char* name) {
  if (v.size() != N)
    throw std::invalid_argument(std::string(name) + " must have shape (" + std::to_string(N) + ",), got (" +
                                std::to_string(v.size()) + ",)");
  return v;
}

template <int N>
Eigen::Matrix<double, N, N> fixed_mat(const Mat& m, const char* name) {
  if (m.rows() != N || m.cols() != N)
    throw std::invalid_argument(std::string(name) + " must have shape (" + std::to_string(N) + ", " +
                                std::to_string(N) + "), got (" + std::to_string(m.rows()) + ", " +
                                std::to_string(m.cols()) + ")");
  return m;
}

Transform transform_of(const std::optional<Eigen::Matrix4d>& H) {
  if (!H) return Transform::identity();
  return Transform::from_matrix(*H);
}

gazectl::ControllerConfig config_of(const Vec3& neck, const Vec3& eye, int switching, bool feedforward, int rule,
                                    double roll, int passes, int level, bool eyes_on_measured_neck, bool torque_limits,
                                    double implausible_speed, int torque_law, int reference, double neck_time,
                                    double eye_time, double delay, bool servo_limits, bool servo_filter,
                                    double servo_margin, double servo_bandwidth, double servo_accel_limit,
                                    double servo_neck_kp, double servo_eye_kp, bool servo_track,
                                    double servo_neck_bandwidth, double servo_eye_bandwidth, double servo_lead,
                                    bool servo_smooth, double observer_bandwidth, double servo_encoder) {
  if (switching < 0 || switching > 2)
    throw std::invalid_argument("switch must be 0 (sign), 1 (sat) or 2 (paper), got " + std::to_string(switching));
  if (rule != 0 && rule != 1) throw std::invalid_argument("rule must be 0 (no_side_tilt) or 1 (fixed_roll)");
  if (level != 0 && level != 1) throw std::invalid_argument("level must be 0 (base) or 1 (gravity)");
  if (torque_law != 0 && torque_law != 1)
    throw std::invalid_argument("torque_law must be 0 (sliding mode) or 1 (computed-torque PD), got " +
                                std::to_string(torque_law));
  if (reference < 0 || reference > 2)
    throw std::invalid_argument("reference must be 0 (direct), 1 (closed loop) or 2 (minimum jerk), got " +
                                std::to_string(reference));
  gazectl::ControllerConfig c;
  c.law.neck = gazectl::SmcGains{neck[0], neck[1], neck[2]};
  c.law.eye = gazectl::SmcGains{eye[0], eye[1], eye[2]};
  c.law.switching = static_cast<gazectl::SwitchFunction>(switching);
  c.feedforward = feedforward;
  c.neck.rule = static_cast<gazectl::NeckRule>(rule);
  c.neck.roll = roll;
  c.neck.passes = passes;
  c.level = static_cast<gazectl::Level>(level);
  c.eyes_on_measured_neck = eyes_on_measured_neck;
  c.torque_limits = torque_limits;
  c.implausible_speed = implausible_speed;
  c.torque_law = static_cast<gazectl::TorqueLaw>(torque_law);
  c.reference = static_cast<gazectl::ReferenceMode>(reference);
  c.neck_time = neck_time;
  c.eye_time = eye_time;
  c.delay = delay;
  c.observer_bandwidth = observer_bandwidth;
  c.servo.limits = servo_limits;
  c.servo.filter = servo_filter;
  c.servo.margin = servo_margin;
  c.servo.bandwidth = servo_bandwidth;
  c.servo.accel_limit = servo_accel_limit;
  c.servo.neck_kp = servo_neck_kp;
  c.servo.eye_kp = servo_eye_kp;
  c.servo.track = servo_track;
  c.servo.neck_bandwidth = servo_neck_bandwidth;
  c.servo.eye_bandwidth = servo_eye_bandwidth;
  c.servo.lead = servo_lead;
  c.servo.smooth = servo_smooth;
  c.servo.encoder = servo_encoder;
  return c;
}

std::string status(gazectl::CommandStatus s) { return gazectl::command_status_name(s); }

// The safety and real-time fields of a configuration (ControllerConfig in controller.hpp); the
// controller's constructor validates them.
gazectl::ControllerConfig with_safety(gazectl::ControllerConfig c, double hold_time, double jump_margin, double runaway_speed,
                                      double runaway_time, double fault_damping, double fault_bandwidth, double stop_time, double max_period,
                                      double settle_gaze_tol, double settle_speed_tol, double settle_time,
                                      double speed_filter_time) {
  c.hold_time = hold_time;
  c.jump_margin = jump_margin;
  c.runaway_speed = runaway_speed;
  c.runaway_time = runaway_time;
  c.fault_damping = fault_damping;
  c.fault_bandwidth = fault_bandwidth;
  c.stop_time = stop_time;
  c.max_period = max_period;
  c.settle_gaze_tol = settle_gaze_tol;
  c.settle_speed_tol = settle_speed_tol;
  c.settle_time = settle_time;
  c.speed_filter_time = speed_filter_time;
  return c;
}

template <class C>
void bind_one(nb::module_& m, const char* name, const char* tick_name) {
  constexpr int N = C::N, NM = C::NM;
  using Tick = typename C::Tick;
  using Head = typename C::Head;
  nb::class_<Tick>(m, tick_name)
      .def_prop_ro("q_des", [](const Tick& t) { return Vec(t.q_des); })
      .def_prop_ro("qd_des", [](const Tick& t) { return Vec(t.qd_des); })
      .def_prop_ro("qdd_des", [](const Tick& t) { return Vec(t.qdd_des); })
      .def_prop_ro("q_ref", [](const Tick& t) { return Vec(t.q_ref); })
      .def_prop_ro("qd_ref", [](const Tick& t) { return Vec(t.qd_ref); })
      .def_prop_ro("qd_cmd", [](const Tick& t) { return Vec(t.qd_cmd); })
      .def_prop_ro("tau", [](const Tick& t) { return Vec(t.tau); })
      .def_prop_ro("tau_control", [](const Tick& t) { return Vec(t.tau_control); })
      .def_prop_ro("S", [](const Tick& t) { return Vec(t.S); })
      .def_prop_ro("saturated", [](const Tick& t) { return static_cast<int>(t.saturated); })
      .def_prop_ro("status", [](const Tick& t) { return static_cast<int>(t.status); })
      .def_prop_ro("has_command", [](const Tick& t) { return t.has_command; })
      .def_prop_ro("ik_held", [](const Tick& t) { return t.ik_held; })
      .def_prop_ro("measurement_ok", [](const Tick& t) { return t.measurement_ok; })
      .def_prop_ro("state", [](const Tick& t) { return std::string(gazectl::state_name(t.state)); })
      .def_prop_ro("reason", [](const Tick& t) { return std::string(gazectl::fault_reason_name(t.reason)); })
      .def_prop_ro("reason_motor", [](const Tick& t) { return t.reason_motor; })
      .def_prop_ro("period", [](const Tick& t) { return t.period; })
      .def_prop_ro("period_ok", [](const Tick& t) { return t.period_ok; })
      .def_prop_ro("settled", [](const Tick& t) { return t.settled; });

  auto meas = [](const Vec& q, const Vec& qd, const std::optional<Eigen::Matrix4d>& H) {
    typename C::Measurement ms;
    ms.q = fixed<NM>(q, "q");
    ms.qd = fixed<NM>(qd, "qd");
    ms.T_world_base = transform_of(H);
    return ms;
  };
  auto fixation_tuple = [](const gazectl::Fixation& f) {
    return nb::make_tuple(Vec3(f.point), nb::make_tuple(f.angles.azimuth, f.angles.elevation, f.angles.vergence), f.valid);
  };

  nb::class_<C>(m, name)
      .def(nb::init<const Head&, const gazectl::ControllerConfig&, double>(), "head"_a, "config"_a, "rate"_a)
      .def("__copy__", [](const C& c) { return C(c); })
      // The commands return gazectl::CommandStatus as its name ("accepted", "refused_inactive", "refused_fault").
      .def("look_at_point", [](C& c, const Vec& p) { return status(c.look_at_point(fixed<3>(p, "point"))); }, "point"_a)
      .def("look_at_direction", [](C& c, const Vec& d) { return status(c.look_at_direction(fixed<3>(d, "direction"))); }, "direction"_a)
      .def("look_at_angles", [](C& c, double az, double el, double ver, bool rel) {
        return status(c.look_at_angles(az, el, ver, rel));
      }, "azimuth"_a, "elevation"_a, "vergence"_a, "relative"_a = false)
      .def("look_at_pixel", [](C& c, const std::string& eye, double u, double v, double depth) {
        return status(c.look_at_pixel(eye_of(eye), u, v, depth));
      }, "eye"_a, "u"_a, "v"_a, "depth"_a)
      .def("activate", [](C& c) { return status(c.activate()); })
      .def("deactivate", [](C& c) { return status(c.deactivate()); })
      .def("reset", [](C& c) { return status(c.reset()); })
      .def_prop_ro("state", [](const C& c) { return std::string(gazectl::state_name(c.state())); })
      .def_prop_ro("fault_reason", [](const C& c) { return std::string(gazectl::fault_reason_name(c.fault_reason())); })
      .def_prop_ro("fault_motor", &C::fault_motor)
      .def("motion_settled", &C::motion_settled)
      .def("filtered_qd", [](const C& c) { return Vec(c.filtered_qd()); })
      .def("block_neck", &C::block_neck, "joint"_a, "value"_a)
      .def("bind_neck", &C::bind_neck, "joint"_a, "lower"_a, "upper"_a)
      .def("clear_neck", &C::clear_neck, "joint"_a)
      .def("neck_range", &C::neck_range, "joint"_a)
      .def("set_intrinsics", [](C& c, const std::string& eye, double fx, double fy, double cx, double cy) {
        c.set_intrinsics(eye_of(eye), gazectl::Intrinsics{fx, fy, cx, cy});
      }, "eye"_a, "fx"_a, "fy"_a, "cx"_a, "cy"_a)
      .def("intrinsics", [](const C& c, const std::string& eye) {
        const gazectl::Intrinsics& k = c.intrinsics(eye_of(eye));
        return nb::make_tuple(k.fx, k.fy, k.cx, k.cy);
      }, "eye"_a)
      .def("stop", [](C& c) { return status(c.stop()); })
      // post(): a command for the next tick, from another thread (gazectl.control.posting)
      .def("post", [](C& c, const std::string& kind, const Vec3& v, double lo, double hi, int joint, const std::string& eye,
                      bool relative) {
        using G = gazectl::GazeCommand;
        G g;
        if (kind == "point") g = G::point(v);
        else if (kind == "direction") g = G::direction(v);
        else if (kind == "angles") g = G::angles(v[0], v[1], v[2], relative);
        else if (kind == "pixel") g = G::pixel(eye_of(eye), v[0], v[1], v[2]);
        else if (kind == "block_neck") g = G::block(joint, lo);
        else if (kind == "bind_neck") g = G::bind(joint, lo, hi);
        else if (kind == "clear_neck") g = G::clear(joint);
        else if (kind == "stop") g = G::stop();
        else if (kind == "activate") g = G::activate();
        else if (kind == "deactivate") g = G::deactivate();
        else if (kind == "reset") g = G::reset();
        else throw std::invalid_argument("post: unknown command '" + kind + "'");
        return status(c.post(g));
      }, "kind"_a, "v"_a, "lo"_a, "hi"_a, "joint"_a, "eye"_a, "relative"_a)
      .def_prop_ro("commands_applied", &C::commands_applied)
      .def_prop_ro("commands_dropped", &C::commands_dropped)
      .def("set_state", [meas](C& c, const Vec& q, const Vec& qd, std::optional<Eigen::Matrix4d> H) {
        c.set_state(meas(q, qd, H));
      }, "q"_a, "qd"_a, "T_world_base"_a = nb::none())
      // period None: the nominal 1 / rate (the C++ overloads without a period).
      .def("update", [meas](C& c, const Vec& q, const Vec& qd, std::optional<Eigen::Matrix4d> H, std::optional<double> period) {
        return period ? c.update(meas(q, qd, H), *period) : c.update(meas(q, qd, H));
      }, "q"_a, "qd"_a, "T_world_base"_a = nb::none(), "period"_a = nb::none())
      .def("update_torques", [meas](C& c, const Vec& q, const Vec& qd, const Mat& M, const Vec& bias,
                                    std::optional<Eigen::Matrix4d> H, std::optional<double> period) {
        const auto ms = meas(q, qd, H);
        const auto Mm = fixed_mat<NM>(M, "M");
        const auto b = fixed<NM>(bias, "bias");
        return period ? c.update_torques(ms, *period, Mm, b) : c.update_torques(ms, Mm, b);
      }, "q"_a, "qd"_a, "M"_a, "bias"_a, "T_world_base"_a = nb::none(), "period"_a = nb::none())
      .def("motion_done", &C::motion_done, "gaze_tol"_a, "speed_tol"_a)
      .def("gaze_errors", [](const C& c, const Vec& q) {
        double e[2] = {0.0, 0.0};
        c.gaze_errors(fixed<N>(q, "q"), e);
        return C::kEyes == 2 ? nb::make_tuple(e[0], e[1]) : nb::make_tuple(e[0]);
      }, "q"_a)
      .def("fixation", [fixation_tuple](const C& c, std::optional<Vec> q) {
        if (!q) return fixation_tuple(c.fixation());
        const typename C::Vector qv = fixed<N>(*q, "q");
        return fixation_tuple(c.fixation(qv));
      }, "q"_a = nb::none())
      .def("angles_of", [](const C& c, const Vec& p) {
        const gazectl::GazeAngles a = c.angles_of(fixed<3>(p, "point"));
        return nb::make_tuple(a.azimuth, a.elevation, a.vergence);
      }, "point"_a)
      .def("point_of", [](const C& c, double az, double el, double ver) {
        return Vec3(c.point_of(gazectl::GazeAngles{az, el, ver}));
      }, "azimuth"_a, "elevation"_a, "vergence"_a)
      .def("pixel_point", [](const C& c, const std::string& eye, double u, double v, double depth, const Vec& q) {
        return Vec3(c.pixel_point(eye_of(eye), u, v, depth, fixed<N>(q, "q")));
      }, "eye"_a, "u"_a, "v"_a, "depth"_a, "q"_a)
      .def("project", [](const C& c, const std::string& eye, const Vec& p, const Vec& q) {
        double u, v, d;
        c.project(eye_of(eye), fixed<3>(p, "point"), fixed<N>(q, "q"), &u, &v, &d);
        return nb::make_tuple(u, v, d);
      }, "eye"_a, "point"_a, "q"_a)
      .def("to_motors", [](const C& c, const Vec& q) { return Vec(c.to_motors(fixed<N>(q, "q"))); }, "q"_a)
      .def("to_control", [](const C& c, const Vec& q) { return Vec(c.to_control(fixed<NM>(q, "q"))); }, "q"_a)
      .def_prop_ro("has_target", &C::has_target)
      .def_prop_ro("looks_along_direction", &C::looks_along_direction)
      .def("target", [](const C& c) { return Vec3(c.target()); })
      .def("direction", [](const C& c) { return Vec3(c.direction()); })
      .def("goal", [](const C& c) {
        const auto& r = c.goal();
        return nb::make_tuple(Vec(r.q), static_cast<int>(r.status), static_cast<int>(r.limited));
      })
      .def("last_tick", [](const C& c) { return c.last_tick(); })
      .def("reference", [](const C& c) { return Vec(c.reference()); })
      .def("hold_posture", [](const C& c) { return Vec(c.hold_posture()); })
      .def("measured_q", [](const C& c) { return Vec(c.measured_q()); })
      .def("measured_qd", [](const C& c) { return Vec(c.measured_qd()); })
      .def("effort_limits", [](const C& c) { return Vec(c.effort_limits()); })
      .def("lower", [](const C& c) {
        Vec v(C::N);
        for (int i = 0; i < C::N; ++i) v[i] = c.lower(i);
        return v;
      })
      .def("upper", [](const C& c) {
        Vec v(C::N);
        for (int i = 0; i < C::N; ++i) v[i] = c.upper(i);
        return v;
      })
      .def_prop_ro("rejected_measurements", &C::rejected_measurements)
      .def_prop_ro("rate", &C::rate)
      .def("head", [](const C& c) { return c.head(); })
      .def("gaze_origin", [](const C& c) { return Vec3(c.gaze_origin()); })
      .def("gaze_frame", [](const C& c) { return gazectl::Mat3(c.gaze_frame()); })
      .def_prop_ro("half_baseline", &C::half_baseline);
}

}  // namespace

void bind_controller(nb::module_& m) {
  nb::class_<gazectl::ControllerConfig>(m, "ControllerConfig");
  m.def("controller_config", &config_of, "neck"_a, "eye"_a, "switch"_a, "feedforward"_a, "rule"_a, "roll"_a,
        "passes"_a, "level"_a, "eyes_on_measured_neck"_a, "torque_limits"_a, "implausible_speed"_a,
        "torque_law"_a = 0, "reference"_a = 0, "neck_time"_a = gazectl::kIcubNeckTrajectoryTime,
        "eye_time"_a = gazectl::kIcubEyesTrajectoryTime, "delay"_a = 0.0, "servo_limits"_a = false,
        "servo_filter"_a = false, "servo_margin"_a = gazectl::ServoOptions{}.margin,
        "servo_bandwidth"_a = gazectl::ServoOptions{}.bandwidth, "servo_accel_limit"_a = gazectl::ServoOptions{}.accel_limit,
        "servo_neck_kp"_a = gazectl::ServoOptions{}.neck_kp, "servo_eye_kp"_a = gazectl::ServoOptions{}.eye_kp,
        "servo_track"_a = false, "servo_neck_bandwidth"_a = gazectl::ServoOptions{}.neck_bandwidth,
        "servo_eye_bandwidth"_a = gazectl::ServoOptions{}.eye_bandwidth,
        "servo_lead"_a = 0.0, "servo_smooth"_a = false, "observer_bandwidth"_a = 0.0, "servo_encoder"_a = 0.0);
  m.def("with_safety", &with_safety, "config"_a, "hold_time"_a, "jump_margin"_a, "runaway_speed"_a, "runaway_time"_a,
        "fault_damping"_a, "fault_bandwidth"_a, "stop_time"_a, "max_period"_a, "settle_gaze_tol"_a, "settle_speed_tol"_a, "settle_time"_a,
        "speed_filter_time"_a);
  bind_one<gazectl::MonoGazeController>(m, "MonoGazeController", "MonoControlTick");
  bind_one<gazectl::StereoGazeController>(m, "StereoGazeController", "StereoControlTick");
  bind_one<gazectl::PanTiltGazeController>(m, "PanTiltGazeController", "PanTiltControlTick");
}
