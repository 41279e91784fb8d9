// gazectl: a gaze controller's tick on its own thread at the control rate (issue 23), for a host
// that cannot promise the rate itself (gazectl serve's Python process, whose threads stall for
// 100 ms and more under load): the rate and the fail-safe (no joint state for comm_timeout: the
// controller deactivated, its outputs holding where last measured) do not depend on the host.
//
//   TickLoop<MonoGazeController> loop(&c, opts);         // opts.dynamics: torque mode (update_torques
//   loop.start();                                         //   with M, bias from MotorDynamics)
//   a front's callback:  loop.push_state(q, qd, stamp);   // one writer at a time; never blocks on the tick
//   the consumer:        n = loop.take(out, max, 0.05);   // waits for the ticks' outputs
//   anything else on c:  { auto lk = loop.lock(); ...; loop.set_controller(&c2); }
//   loop.stop();
//
// When it ticks: as soon as a new joint state has arrived, no sooner than half a period after the
// last tick, and at the latest one period after the last tick (the control rate is a floor; a state
// waits for the tick at most the time the tick takes). Nothing before the first joint state. Each
// tick passes the measured period (steady clock) to the controller; the first the nominal one. A
// tick later than 1.5 periods after the one before is an overrun (counted).
// A tick without a new state ticks the newest one again, which the controller takes as measured
// then: its jump check allows the next state a period's motion at the velocity limit plus
// jump_margin. So the floor holds only while the newest state is at most `stale_after` old
// (jump_margin / the fastest motor's velocity limit: the motion the margin covers): a later state
// (a robot or a host that stalls 20 ms in a saccade) is waited for, and ticked at its arrival with
// the measured period since the last tick, which covers the head's motion meanwhile (a stale
// state ticked at the rate would have made it a jump, and after hold_time a fault). Not an overrun.
// At comm_timeout the silence's tick; while silent, the floor again (the hold).
//
// Each tick, in order: the newest joint state (if any came since the last tick: `fresh`) and base
// pose; the robot's silence (no fresh state for comm_timeout since the last one arrived, while
// comm_ok: comm_timeout this tick, comm_ok false, and an active controller deactivated: auto
// inactive) or its return (a fresh state while not comm_ok: comm_restored; `relatch` when the
// controller is still the one deactivated for the silence, for the host to latch a new one at the
// new posture: activate() would keep the servo shaping's state; the old one ticked at rest at the
// new posture first, so that its hold, a refused state's included, is there); the controller's update (or
// update_torques with M(q), b(q, qd) from the dynamics); the tick's Output into a bounded ring
// (full: the output is dropped and counted), the consumer woken.
//
// Threads. The tick thread owns the controller while it ticks; lock() gives another thread the
// controller between ticks (its direct methods, a swap by set_controller); the tick waits for the
// lock (so keep it short: while it is held, nothing ticks). Commands from another thread go to the
// controller's own lock-free mailbox (post()) without the lock. push_state and set_base are
// triple buffers (one writer each; the tick takes the newest whole value; no lock the tick can
// block on but the wake-up's, held only around a notification); take is the ring's one consumer.
// The tick does not allocate on valid input (tests/cpp/test_tick_loop.cpp counts; but the tick of
// a relatch: set_state's names); the ring is allocated at construction. ThreadSanitizer-clean (test_tick_loop_tsan).
// Units: seconds (the steady clock's: CLOCK_MONOTONIC on Linux, Python's time.perf_counter), radians.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "gazectl/controller.hpp"
#include "gazectl/dynamics.hpp"

namespace gazectl {

// The newest value of one writer for one reader (a triple buffer): write() and take() never block,
// never allocate, and the reader sees whole values only (an acquire-release exchange of the middle
// slot's index hands a value over).
template <class T>
class LatestValue {
 public:
  void write(const T& v) noexcept {
    buf_[back_] = v;
    back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex;
  }
  bool fresh() const noexcept { return (middle_.load(std::memory_order_acquire) & kFresh) != 0; }
  // The newest value if one was written since the last take (else nullptr); valid until the next take.
  const T* take() noexcept {
    if (!fresh()) return nullptr;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return &buf_[front_];
  }

 private:
  static constexpr unsigned kFresh = 4, kIndex = 3;
  T buf_[3];
  unsigned back_ = 0, front_ = 2;     // the writer's, the reader's
  std::atomic<unsigned> middle_{1};
};

template <class Controller>
class TickLoop {
 public:
  static constexpr int N = Controller::N, NM = Controller::NM, kEyes = Controller::kEyes;
  using MotorVector = Eigen::Matrix<double, NM, 1>;
  using Dynamics = MotorDynamics<NM, 0>;
  using Clock = std::chrono::steady_clock;

  struct Options {
    double rate = 1000.0;          // [Hz] the control rate
    double comm_timeout = 0.1;     // [s] no joint state for this long: the robot is silent
    const Dynamics* dynamics = nullptr;  // torque mode (update_torques); nullptr: update
    int ring = 1024;               // the outputs the ring holds for the consumer
    // [s] a joint state this old is not ticked again at the floor (above; +inf: always)
    double stale_after = std::numeric_limits<double>::infinity();
  };

  // One tick's output: what the host publishes and turns into events.
  struct Output {
    std::uint64_t tick = 0;        // 1, 2, ...: the tick's number
    std::uint64_t seq = 0;         // the joint state's number (1, 2, ... in push_state order)
    std::uint64_t generation = 0;  // the controller's (set_controller counts)
    bool fresh = false;            // the tick took a joint state that came since the last tick
    double time = 0.0;             // [s] the tick's start (steady clock)
    double period = 0.0;           // [s] since the last tick (NaN: the first)
    double stamp = 0.0;            // the joint state's own stamp, as given
    double arrival = 0.0;          // [s] when the joint state was pushed (steady clock)
    bool overrun = false;          // more than 1.5 periods since the last tick (a stale state's wait aside)
    bool comm_ok = true;
    bool comm_timeout = false;     // the silence was seen this tick (`age` since the last arrival)
    bool comm_restored = false;    // a joint state after the silence
    bool relatch = false;          // ... and the controller is the one deactivated for the silence
    double age = 0.0;              // [s] comm_timeout: the time since the last joint state arrived
    MotorVector q = MotorVector::Zero(), qd = MotorVector::Zero();  // the measurement ticked with
    MotorVector q_ref = MotorVector::Zero(), qd_ref = MotorVector::Zero(), qd_cmd = MotorVector::Zero(),
                tau = MotorVector::Zero();
    ControllerState state = ControllerState::Active;
    FaultReason reason = FaultReason::None;
    int reason_motor = -1;
    Status status = Status::InvalidInput;
    bool measurement_ok = true, settled = false, has_target = false;
    long commands_applied = 0;           // the controller's commands_applied() after the tick
    Vec3 target = Vec3::Zero();          // [m, world] the commanded target (has_target)
    double gaze_errors[2] = {0.0, 0.0};  // [rad] each eye's (kEyes), at the measured posture
    Vec3 fixation = Vec3::Zero();        // [m, world]
    bool fixation_valid = false;
    double angles[3] = {0.0, 0.0, 0.0};  // [rad] the fixation's azimuth, elevation, vergence
  };

  // Throws std::invalid_argument on a null controller, a rate or comm_timeout not finite and > 0, a
  // ring of fewer than 2 outputs.
  TickLoop(Controller* c, const Options& o) : c_(c), opt_(o) {
    if (c == nullptr) throw std::invalid_argument("TickLoop: no controller");
    if (!(std::isfinite(o.rate) && o.rate > 0.0))
      throw std::invalid_argument("TickLoop: rate must be finite and > 0 [Hz], got " + std::to_string(o.rate));
    if (!(std::isfinite(o.comm_timeout) && o.comm_timeout > 0.0))
      throw std::invalid_argument("TickLoop: comm_timeout must be finite and > 0 [s], got " + std::to_string(o.comm_timeout));
    if (!(o.stale_after > 0.0))
      throw std::invalid_argument("TickLoop: stale_after must be > 0 [s] (+inf: off), got " + std::to_string(o.stale_after));
    if (o.ring < 2) throw std::invalid_argument("TickLoop: the ring must hold at least 2 outputs, got " + std::to_string(o.ring));
    ring_.resize(static_cast<std::size_t>(o.ring));
    state_.store(static_cast<std::uint8_t>(c->state()));
  }
  TickLoop(const TickLoop&) = delete;
  TickLoop& operator=(const TickLoop&) = delete;
  ~TickLoop() { stop(); }

  void start() {
    std::lock_guard<std::mutex> g(life_);
    if (thread_.joinable()) throw std::logic_error("TickLoop: already started");
    {
      std::lock_guard<std::mutex> w(wake_m_);
      stop_.store(false);
    }
    thread_ = std::thread([this] { run(); });
  }
  // Stops and joins the tick thread (a tick under way finishes); the consumer's take returns.
  void stop() {
    std::lock_guard<std::mutex> g(life_);
    {
      std::lock_guard<std::mutex> w(wake_m_);
      stop_.store(true);
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
    {
      std::lock_guard<std::mutex> w(out_m_);
    }
    out_cv_.notify_all();
  }

  // A joint state (motor coordinates) with its stamp; one writing thread at a time. Nothing is
  // checked here (the controller rejects an implausible one).
  void push_state(const MotorVector& q, const MotorVector& qd, double stamp) noexcept {
    JointState s;
    s.q = q;
    s.qd = qd;
    s.stamp = stamp;
    s.arrival = now();
    s.seq = ++pushed_;
    states_.write(s);
    {
      std::lock_guard<std::mutex> w(wake_m_);
    }
    wake_.notify_one();
  }
  // The base in the world (stabilization: the integrated gyro); identity until set. One writer.
  void set_base(const Transform& T) noexcept { base_.write(T); }

  // Up to `max` outputs, oldest first, into out; waits up to `timeout` [s] for the first. The one
  // consumer. Returns how many.
  std::size_t take(Output* out, std::size_t max, double timeout) {
    const std::size_t cap = ring_.size();
    std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == t) {
      std::unique_lock<std::mutex> lk(out_m_);
      out_cv_.wait_for(lk, std::chrono::duration<double>(timeout > 0.0 ? timeout : 0.0),
                       [&] { return head_.load(std::memory_order_acquire) != t || stopped(); });
    }
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    std::size_t n = 0;
    for (; t != h && n < max; ++t, ++n) out[n] = ring_[t % cap];
    tail_.store(t, std::memory_order_release);
    return n;
  }

  // The controller between ticks: while the returned lock is held the tick thread waits.
  std::unique_lock<std::mutex> lock() { return std::unique_lock<std::mutex>(ctl_m_); }
  // Hands the loop another controller (call with lock() held); the next tick ticks it. Returns its
  // generation (the outputs' from then on).
  std::uint64_t set_controller(Controller* c) {
    if (c == nullptr) throw std::invalid_argument("TickLoop: no controller");
    c_ = c;
    state_.store(static_cast<std::uint8_t>(c->state()));
    return generation_.fetch_add(1) + 1;
  }
  Controller* controller() const noexcept { return c_; }  // with lock() held

  // The controller's state after the last tick (or set_controller), any thread.
  ControllerState state() const noexcept { return static_cast<ControllerState>(state_.load()); }
  std::uint64_t ticks() const noexcept { return ticks_.load(); }
  std::uint64_t overruns() const noexcept { return overruns_.load(); }
  std::uint64_t dropped() const noexcept { return dropped_.load(); }  // outputs the full ring lost
  std::uint64_t generation() const noexcept { return generation_.load(); }
  bool comm_ok() const noexcept { return comm_ok_.load(); }
  const Options& options() const noexcept { return opt_; }
  static double now() noexcept { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

 private:
  struct JointState {
    MotorVector q = MotorVector::Zero(), qd = MotorVector::Zero();
    double stamp = 0.0, arrival = 0.0;
    std::uint64_t seq = 0;
  };

  bool stopped() const noexcept { return stop_.load(); }

  void run() {
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / opt_.rate));
    const auto half = period / 2;
    bool started = false, waited = false;
    Clock::time_point last;
    for (;;) {
      {
        std::unique_lock<std::mutex> lk(wake_m_);
        for (;;) {
          if (stop_.load()) return;
          const bool fresh = states_.fresh();
          if (!started) {
            if (fresh) break;
            wake_.wait(lk);
            continue;
          }
          const Clock::time_point t = Clock::now();
          if (fresh && t >= last + half) break;
          if (!fresh && t >= last + period) {
            // the newest state's age: ticked again while young, at the silence, and while silent
            const double age = std::chrono::duration<double>(t.time_since_epoch()).count() - js_.arrival;
            if (age <= opt_.stale_after || age > opt_.comm_timeout || !comm_ok_.load(std::memory_order_relaxed)) break;
            waited = true;  // stale: the next state, or the silence's tick
            wake_.wait_until(lk, Clock::time_point(std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(js_.arrival + opt_.comm_timeout))) +
                                     std::chrono::microseconds(1));
            continue;
          }
          wake_.wait_until(lk, fresh ? last + half : last + period);
        }
      }
      const Clock::time_point t = Clock::now();
      const double dt = started ? std::chrono::duration<double>(t - last).count() : std::numeric_limits<double>::quiet_NaN();
      last = t;
      started = true;
      tick(std::chrono::duration<double>(t.time_since_epoch()).count(), dt, waited);
      waited = false;
    }
  }

  void tick(double t, double dt, bool waited) noexcept {
    Output& o = scratch_;
    o = Output();
    o.time = t;
    o.period = dt;
    o.overrun = !waited && dt > 1.5 / opt_.rate;  // (a stale state's wait is none)
    if (o.overrun) overruns_.fetch_add(1, std::memory_order_relaxed);
    if (const JointState* s = states_.take()) {
      js_ = *s;
      o.fresh = true;
    }
    if (const Transform* T = base_.take()) T_ = *T;
    o.seq = js_.seq;
    o.stamp = js_.stamp;
    o.arrival = js_.arrival;
    o.q = js_.q;
    o.qd = js_.qd;
    {
      std::lock_guard<std::mutex> g(ctl_m_);
      Controller& c = *c_;
      o.generation = generation_.load(std::memory_order_relaxed);
      if (!o.fresh && comm_ok_.load(std::memory_order_relaxed) && t - js_.arrival > opt_.comm_timeout) {
        comm_ok_.store(false);
        o.comm_timeout = true;
        o.age = t - js_.arrival;
        if (c.state() == ControllerState::Active) {
          c.deactivate();
          auto_inactive_ = true;
        }
      } else if (o.fresh && !comm_ok_.load(std::memory_order_relaxed)) {
        comm_ok_.store(true);
        o.comm_restored = true;
        o.relatch = auto_inactive_ && c.state() == ControllerState::Inactive;
        auto_inactive_ = false;
      }
      o.comm_ok = comm_ok_.load(std::memory_order_relaxed);
      typename Controller::Measurement m;
      m.q = js_.q;
      m.qd = js_.qd;
      m.T_world_base = T_;
      bool nominal = std::isnan(dt);  // the first tick: the nominal period
      if (o.relatch) {
        // a tick at rest at the new posture first: its output (and the last valid one, should the
        // new state be refused) holds there, not at the posture before the silence
        // (set_state: a deliberate teleport for its jump check; it builds its error messages'
        // names, the one allocation of a tick here, once per return of the robot)
        typename Controller::Measurement m0 = m;
        m0.qd.setZero();
        c.set_state(m0);
        update(c, m0, nominal, dt);
        nominal = true;
      }
      const typename Controller::Tick* u = &update(c, m, nominal, dt);
      o.q_ref = u->q_ref;
      o.qd_ref = u->qd_ref;
      o.qd_cmd = u->qd_cmd;
      o.tau = u->tau;
      o.state = u->state;
      o.reason = u->reason;
      o.reason_motor = u->reason_motor;
      o.status = u->status;
      o.measurement_ok = u->measurement_ok;
      o.settled = u->settled;
      o.has_target = c.has_target();
      o.commands_applied = c.commands_applied();
      o.target = c.target();
      c.gaze_errors(c.measured_q(), o.gaze_errors);
      const Fixation f = c.fixation();
      o.fixation = f.point;
      o.fixation_valid = f.valid;
      o.angles[0] = f.angles.azimuth;
      o.angles[1] = f.angles.elevation;
      o.angles[2] = f.angles.vergence;
      state_.store(static_cast<std::uint8_t>(u->state));
    }
    o.tick = ticks_.load(std::memory_order_relaxed) + 1;
    const std::size_t cap = ring_.size();
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= cap) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
    } else {
      ring_[h % cap] = o;
      head_.store(h + 1, std::memory_order_release);
    }
    ticks_.store(o.tick);
    {
      std::lock_guard<std::mutex> g(out_m_);
    }
    out_cv_.notify_one();
  }

  const typename Controller::Tick& update(Controller& c, const typename Controller::Measurement& m, bool nominal,
                                         double dt) noexcept {
    if (opt_.dynamics != nullptr) {
      opt_.dynamics->terms(m.q, m.qd, &M_, &b_);
      return nominal ? c.update_torques(m, M_, b_) : c.update_torques(m, dt, M_, b_);
    }
    return nominal ? c.update(m) : c.update(m, dt);
  }

  Controller* c_;  // guarded by ctl_m_
  const Options opt_;
  // the tick thread's own
  JointState js_;
  Transform T_ = Transform::identity();
  typename Dynamics::MotorMatrix M_ = Dynamics::MotorMatrix::Zero();
  typename Dynamics::MotorVector b_ = Dynamics::MotorVector::Zero();
  bool auto_inactive_ = false;
  Output scratch_;
  // inputs
  LatestValue<JointState> states_;
  LatestValue<Transform> base_;
  std::uint64_t pushed_ = 0;  // the writer's
  // the ring (single producer: the tick; single consumer: take)
  std::vector<Output> ring_;
  std::atomic<std::uint64_t> head_{0}, tail_{0};
  // counters, state
  std::atomic<std::uint64_t> ticks_{0}, overruns_{0}, dropped_{0}, generation_{0};
  std::atomic<std::uint8_t> state_{0};
  std::atomic<bool> comm_ok_{true};
  // threads
  std::mutex ctl_m_;
  std::mutex wake_m_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};  // set under wake_m_ (the tick's wait)
  std::mutex out_m_;
  std::condition_variable out_cv_;
  std::mutex life_;
  std::thread thread_;
};

}  // namespace gazectl
