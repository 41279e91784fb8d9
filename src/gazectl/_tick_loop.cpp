// Python bindings of the controller's tick on its own thread (include/gazectl/tick_loop.hpp), part
// of gazectl._core. Bindings only; the Python side is gazectl.serve.loop.
//
//   _core.MonoTickLoop(controller, rate, comm_timeout, head=None, ring=1024)   (Stereo..., PanTilt...)
//       controller: the C++ controller of a gazectl.control.GazeController (its ._c), kept alive
//       here while the loop may tick it; head: the head's core object for torque mode (the loop
//       builds its MotorDynamics: update_torques with M(q), b(q, qd)), None: update.
//     .start(), .stop()                     the thread (stop joins it; the GIL released meanwhile)
//     .push_state(q, qd, stamp)             a joint state (motor coordinates)
//     .set_base(T)                          the base's 4x4 pose in the world (None: identity)
//     .take(max, timeout) -> [TickOutput]   the outputs since the last take, oldest first; waits up
//                                           to timeout [s] for one with the GIL released
//     .acquire(), .release()                the controller between ticks (the GIL released while
//                                           acquiring); the tick waits meanwhile
//     .set_controller(controller) -> int    with acquire() held: the loop ticks this one from now on
//     .state, .ticks, .overruns, .dropped, .generation, .comm_ok, .now()
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gazectl/pan_tilt_controller.hpp"
#include "gazectl/tick_loop.hpp"
#include "gazectl/tree.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Vec = Eigen::VectorXd;

template <class C>
class LoopPy {
 public:
  using L = gazectl::TickLoop<C>;
  using Output = typename L::Output;
  using MV = typename L::MotorVector;

  LoopPy(nb::object controller, double rate, double comm_timeout, nb::object head, int ring, double stale_after)
      : ctl_(controller) {
    typename L::Options o;
    o.rate = rate;
    o.comm_timeout = comm_timeout;
    o.ring = ring;
    o.stale_after = stale_after;
    if (!head.is_none()) {
      dyn_ = std::make_unique<typename L::Dynamics>(gazectl::head_tree(nb::cast<const typename C::Head&>(head)));
      o.dynamics = dyn_.get();
    }
    loop_ = std::make_unique<L>(nb::cast<C*>(controller), o);
  }
  ~LoopPy() {
    nb::gil_scoped_release g;
    loop_->stop();
  }

  void start() { loop_->start(); }
  void stop() {
    nb::gil_scoped_release g;
    loop_->stop();
  }
  void push_state(const Vec& q, const Vec& qd, double stamp) { loop_->push_state(motors(q, "q"), motors(qd, "qd"), stamp); }
  void set_base(const std::optional<Eigen::Matrix4d>& T) {
    loop_->set_base(T ? gazectl::Transform::from_matrix(*T) : gazectl::Transform::identity());
  }
  std::vector<Output> take(int max, double timeout) {
    if (max < 1) throw std::invalid_argument("take: max must be >= 1, got " + std::to_string(max));
    std::vector<Output> out(static_cast<std::size_t>(max));
    std::size_t n;
    {
      nb::gil_scoped_release g;
      n = loop_->take(out.data(), out.size(), timeout);
    }
    out.resize(n);
    return out;
  }
  void acquire() {
    if (lock_.owns_lock()) throw std::logic_error("acquire: already held");
    std::unique_lock<std::mutex> lk;
    {
      nb::gil_scoped_release g;
      lk = loop_->lock();
    }
    lock_ = std::move(lk);
  }
  void release() {
    if (!lock_.owns_lock()) throw std::logic_error("release: not held");
    lock_.unlock();
    lock_ = std::unique_lock<std::mutex>();
    old_ = nb::object();  // the controller before the last swap: no tick uses it now
  }
  std::uint64_t set_controller(nb::object controller) {
    if (!lock_.owns_lock()) throw std::logic_error("set_controller: acquire() first");
    const std::uint64_t g = loop_->set_controller(nb::cast<C*>(controller));
    old_ = ctl_;
    ctl_ = controller;
    return g;
  }
  L& loop() { return *loop_; }

 private:
  static MV motors(const Vec& v, const char* name) {
    if (v.size() != L::NM)
      throw std::invalid_argument(std::string(name) + " must have shape (" + std::to_string(L::NM) + ",), got (" +
                                  std::to_string(v.size()) + ",)");
    return v;
  }
  nb::object ctl_, old_;
  std::unique_ptr<typename L::Dynamics> dyn_;
  std::unique_ptr<L> loop_;
  std::unique_lock<std::mutex> lock_;
};

template <class C>
void bind_tick_loop_of(nb::module_& m, const char* name, const char* out_name) {
  using P = LoopPy<C>;
  using O = typename P::Output;
  constexpr int kEyes = C::kEyes;
  nb::class_<O>(m, out_name)
      .def_ro("tick", &O::tick)
      .def_ro("seq", &O::seq)
      .def_ro("generation", &O::generation)
      .def_ro("fresh", &O::fresh)
      .def_ro("time", &O::time)
      .def_ro("period", &O::period)
      .def_ro("stamp", &O::stamp)
      .def_ro("arrival", &O::arrival)
      .def_ro("overrun", &O::overrun)
      .def_ro("comm_ok", &O::comm_ok)
      .def_ro("comm_timeout", &O::comm_timeout)
      .def_ro("comm_restored", &O::comm_restored)
      .def_ro("relatch", &O::relatch)
      .def_ro("age", &O::age)
      .def_prop_ro("q", [](const O& o) { return Vec(o.q); })
      .def_prop_ro("qd", [](const O& o) { return Vec(o.qd); })
      .def_prop_ro("q_ref", [](const O& o) { return Vec(o.q_ref); })
      .def_prop_ro("qd_ref", [](const O& o) { return Vec(o.qd_ref); })
      .def_prop_ro("qd_cmd", [](const O& o) { return Vec(o.qd_cmd); })
      .def_prop_ro("tau", [](const O& o) { return Vec(o.tau); })
      .def_prop_ro("state", [](const O& o) { return std::string(gazectl::state_name(o.state)); })
      .def_prop_ro("reason", [](const O& o) { return std::string(gazectl::fault_reason_name(o.reason)); })
      .def_ro("reason_motor", &O::reason_motor)
      .def_prop_ro("status", [](const O& o) { return static_cast<int>(o.status); })
      .def_ro("measurement_ok", &O::measurement_ok)
      .def_ro("settled", &O::settled)
      .def_ro("has_target", &O::has_target)
      .def_ro("commands_applied", &O::commands_applied)
      .def_prop_ro("target", [](const O& o) { return gazectl::Vec3(o.target); })
      .def_prop_ro("gaze_errors", [](const O& o) {
        return kEyes == 2 ? nb::make_tuple(o.gaze_errors[0], o.gaze_errors[1]) : nb::make_tuple(o.gaze_errors[0]);
      })
      .def_prop_ro("fixation", [](const O& o) { return gazectl::Vec3(o.fixation); })
      .def_ro("fixation_valid", &O::fixation_valid)
      .def_prop_ro("angles", [](const O& o) { return nb::make_tuple(o.angles[0], o.angles[1], o.angles[2]); });

  nb::class_<P>(m, name)
      .def(nb::init<nb::object, double, double, nb::object, int, double>(), "controller"_a, "rate"_a, "comm_timeout"_a,
           "head"_a = nb::none(), "ring"_a = 1024, "stale_after"_a = std::numeric_limits<double>::infinity())
      .def("start", &P::start)
      .def("stop", &P::stop)
      .def("push_state", &P::push_state, "q"_a, "qd"_a, "stamp"_a)
      .def("set_base", &P::set_base, "T"_a = nb::none())
      .def("take", &P::take, "max"_a, "timeout"_a)
      .def("acquire", &P::acquire)
      .def("release", &P::release)
      .def("set_controller", &P::set_controller, "controller"_a)
      .def_prop_ro("state", [](P& p) { return std::string(gazectl::state_name(p.loop().state())); })
      .def_prop_ro("ticks", [](P& p) { return p.loop().ticks(); })
      .def_prop_ro("overruns", [](P& p) { return p.loop().overruns(); })
      .def_prop_ro("dropped", [](P& p) { return p.loop().dropped(); })
      .def_prop_ro("generation", [](P& p) { return p.loop().generation(); })
      .def_prop_ro("comm_ok", [](P& p) { return p.loop().comm_ok(); })
      .def_static("now", &P::L::now);
}

}  // namespace

void bind_tick_loop(nb::module_& m) {
  bind_tick_loop_of<gazectl::MonoGazeController>(m, "MonoTickLoop", "MonoTickOutput");
  bind_tick_loop_of<gazectl::StereoGazeController>(m, "StereoTickLoop", "StereoTickOutput");
  bind_tick_loop_of<gazectl::PanTiltGazeController>(m, "PanTiltTickLoop", "PanTiltTickOutput");
}
