// The controller's tick on its own thread (include/gazectl/tick_loop.hpp), by the steady clock:
//  1. the rate: joint states pushed at 1 kHz by a robot thread; the ticks follow them (one fresh
//     state per tick, the median period within 10 % of 1 ms), no output dropped;
//  2. the fail-safe: the robot falls silent; within comm_timeout (+ a few ms of scheduling) of its
//     last state a tick reports comm_timeout and the controller is inactive, its outputs holding
//     where last measured (q_ref = the last q; torque mode: tau = G(q) from the loop's own dynamics);
//     it keeps ticking at the rate meanwhile; a state again: comm_restored with relatch;
//  3. the same while another thread holds for 300 ms the lock of the host the consumer takes after
//     each output batch (a stalled host: nothing on the host side runs): the tick does not wait for it;
//  4. no allocation while it runs (global operator new counted on every thread, alloc_counter.hpp);
//  5. a stress for ThreadSanitizer (test_tick_loop_tsan): a robot thread pushing as fast as it can
//     states whose values are functions of their number, a commanding thread posting, a host thread
//     taking the controller (lock()) and swapping two controllers, the consumer checking that each
//     output's measurement is one whole state (never torn), numbers and generations in order, and
//     (a slow consumer now and then) every tick either taken or counted as dropped;
//  6. a late state (stale_after 5 ms): the states stop for 25 ms; no tick of the stale state after
//     5 ms, the late one ticked at its arrival with the measured period, not an overrun, the controller
//     still active; with stale_after off the gap is ticked at the rate (the check can fail).
// argv[1]: the stress's seconds (default 2); argv[2] = "tsan": no timing checks (TSan slows the tick).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "check.hpp"
#include "controller_rig.hpp"
#include "gazectl/tick_loop.hpp"
#include "gazectl/tree.hpp"

#include "alloc_counter.hpp"

using namespace gazectl;
using Loop = TickLoop<MonoGazeController>;
using Out = Loop::Output;
using MV = Loop::MotorVector;
using std::chrono::duration;

static bool g_timing = true;

static void sleep_s(double s) { std::this_thread::sleep_for(duration<double>(s)); }

// The posture of state n: every joint a function of n within its limits.
static MV posture(std::uint64_t n) {
  MV q;
  for (int i = 0; i < 5; ++i) q[i] = 0.05 * std::sin(1e-3 * double(n) + i);
  return q;
}

// Pushes states at `rate` until told to stop; `last` the push time of the last one.
struct Robot {
  Loop& loop;
  double rate;
  std::atomic<bool> feeding{true}, done{false};
  std::atomic<double> last{0.0};
  std::atomic<std::uint64_t> n{0};
  std::thread th;
  Robot(Loop& l, double r) : loop(l), rate(r) {
    th = std::thread([this] {
      auto next = std::chrono::steady_clock::now();
      while (!done.load()) {
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(duration<double>(1.0 / rate));
        std::this_thread::sleep_until(next);
        if (!feeding.load()) continue;
        const std::uint64_t k = ++n;
        loop.push_state(posture(k), MV::Zero(), double(k));
        last.store(Loop::now());
      }
    });
  }
  ~Robot() {
    done = true;
    th.join();
  }
};

// Drains the loop into `got` (preallocated) on its own thread.
struct Consumer {
  Loop& loop;
  std::vector<Out> got, buf;
  std::size_t count = 0;
  std::atomic<bool> done{false};
  std::mutex m;
  std::thread th;
  std::mutex* host;
  // host: a lock of the host the consumer takes after each take (the GIL, say), or nullptr
  Consumer(Loop& l, std::size_t cap, std::mutex* h) : loop(l), got(cap), buf(256), host(h) {
    th = std::thread([this] {
      while (!done.load()) {
        const std::size_t k = loop.take(buf.data(), buf.size(), 0.01);
        std::unique_lock<std::mutex> hl;
        if (host != nullptr) hl = std::unique_lock<std::mutex>(*host);
        std::lock_guard<std::mutex> g(m);
        for (std::size_t i = 0; i < k && count < got.size(); ++i) got[count++] = buf[i];
      }
    });
  }
  std::vector<Out> since(std::size_t from) {
    std::lock_guard<std::mutex> g(m);
    return std::vector<Out>(got.begin() + long(from), got.begin() + long(count));
  }
  std::size_t size() {
    std::lock_guard<std::mutex> g(m);
    return count;
  }
  ~Consumer() {
    done = true;
    th.join();
  }
};

static double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// 1-4 for one actuator kind; `stall`: a host thread holds a mutex the consumer needs meanwhile.
static void rate_and_silence(bool torque, bool stall) {
  const char* kind = torque ? "torque" : "position";
  const HeadModel h = icub();
  const MotorDynamics<5, 0> dyn(head_tree(h));
  MonoGazeController c(h);
  c.look_at_point(Vec3(-1.0, 0.1, 0.4));
  Loop::Options o;
  o.rate = 1000.0;
  o.comm_timeout = 0.1;
  o.dynamics = torque ? &dyn : nullptr;
  o.ring = 4096;
  Loop loop(&c, o);
  std::mutex host;  // the host's lock (the GIL, or one its consumer needs)
  Consumer cons(loop, 20000, &host);
  std::unique_lock<std::mutex> held(host, std::defer_lock);
  loop.start();
  {
    Robot robot(loop, 1000.0);
    sleep_s(0.5);
    const std::size_t from = cons.size();
    const long a0 = g_allocations.load();
    g_counting = true;
    sleep_s(0.5);
    g_counting = false;
    const long allocs = g_allocations.load() - a0;
    std::vector<Out> v = cons.since(from);
    std::vector<double> periods;
    long fresh = 0;
    for (const Out& x : v) {
      periods.push_back(x.period);
      fresh += x.fresh;
    }
    CHECK_MSG(allocs == 0, "%s: %ld allocations while it ran", kind, allocs);
    CHECK_MSG(loop.dropped() == 0, "%s: %llu outputs dropped", kind, (unsigned long long)loop.dropped());
    if (g_timing) {
      const double p = median(periods);
      CHECK_MSG(std::abs(p - 1e-3) < 1e-4, "%s: median period %.3g ms", kind, p * 1e3);
      CHECK_MSG(v.size() > 400 && double(fresh) > 0.8 * double(v.size()), "%s: %zu ticks in 0.5 s, %ld fresh", kind, v.size(), fresh);
    }
    std::printf("%s: %zu ticks in 0.5 s at 1 kHz states, %ld fresh, median period %.4f ms, %llu overruns, 0 allocations\n",
                kind, v.size(), fresh, median(periods) * 1e3, (unsigned long long)loop.overruns());
    // the robot falls silent (and, with `stall`, the host stalls: it cannot deactivate anything)
    if (stall) held.lock();
    const std::size_t from2 = cons.size();
    robot.feeding = false;
    sleep_s(0.3);
    const double last = robot.last.load();
    if (stall) held.unlock();
    sleep_s(0.05);  // the consumer catches up
    v = cons.since(from2);
    const Out* to = nullptr;
    for (const Out& x : v)
      if (x.comm_timeout) to = &x;
    CHECK_MSG(to != nullptr, "%s: no comm_timeout in 0.3 s of silence", kind);
    if (to != nullptr) {
      CHECK_MSG(to->age >= o.comm_timeout, "%s: comm_timeout after %.4f s", kind, to->age);
      if (g_timing) CHECK_MSG(to->time - last <= o.comm_timeout + 0.01, "%s: comm_timeout %.4f s after the last state", kind, to->time - last);
      CHECK(to->state == ControllerState::Inactive && !to->comm_ok);
      long after = 0, held_ok = 0;
      for (const Out& x : v)
        if (x.time > to->time) {
          ++after;
          held_ok += x.state == ControllerState::Inactive && (x.q_ref - x.q).norm() < 1e-12 && x.qd_ref.norm() == 0.0 &&
                     (!torque || (x.tau - dyn.gravity(x.q)).norm() < 1e-9 * (1.0 + dyn.gravity(x.q).norm()));
        }
      CHECK_MSG(after > 0 && held_ok == after, "%s: %ld of %ld ticks after the silence held where measured", kind, held_ok, after);
      const double silent = v.back().time - to->time;
      if (g_timing) CHECK_MSG(double(after) > 0.8 * silent * o.rate, "%s: %ld ticks in %.3f s of silence", kind, after, silent);
      std::printf("%s%s: comm_timeout %.4f s after the last state (age %.4f s), then %ld ticks in %.3f s, all holding\n", kind,
                  stall ? " (host stalled 0.3 s)" : "", to->time - last, to->age, after, silent);
    }
    CHECK(c.state() == ControllerState::Inactive || !g_timing);
    const std::size_t from3 = cons.size();
    robot.feeding = true;
    sleep_s(0.05);
    v = cons.since(from3);
    const auto back = std::find_if(v.begin(), v.end(), [](const Out& x) { return x.comm_restored; });
    CHECK_MSG(back != v.end() && back->relatch && back->comm_ok, "%s: no comm_restored with relatch", kind);
  }
  loop.stop();
}

// 5. The stress: every thread at once.
static void stress(double seconds) {
  const HeadModel h = icub();
  MonoGazeController a(h, rig::teleport()), b(h, rig::teleport());
  Loop::Options o;
  o.comm_timeout = 0.002;  // silences happen (the robot pauses now and then): the deactivation path too
  o.ring = 64;             // a full ring happens too
  Loop loop(&a, o);
  std::atomic<bool> done{false};
  std::atomic<long> swaps{0}, posted{0};
  std::mutex post_m;  // one posting thread at a time: the commander and a swap's carry-over
  loop.start();
  std::thread robot([&] {
    std::uint64_t n = 0;
    while (!done.load()) {
      ++n;
      MV q = posture(n);
      loop.push_state(q, MV::Zero(), double(n));
      if (n % 5000 == 0) sleep_s(0.005);  // a silence
    }
  });
  std::thread commander([&] {
    long k = 0;
    while (!done.load()) {
      {
        std::lock_guard<std::mutex> g(post_m);
        auto lk = loop.lock();  // which controller: the host's knowledge, read under its lock
        MonoGazeController* c = loop.controller();
        lk.unlock();
        const GazeCommand cmd = k % 7 == 6 ? GazeCommand::activate() : GazeCommand::point(Vec3(-1.0, 0.1 * std::sin(k), 0.3));
        if (c->post(cmd) == CommandStatus::Accepted) posted.fetch_add(1);
      }
      ++k;
      std::this_thread::yield();
    }
  });
  std::thread host([&] {
    while (!done.load()) {
      sleep_s(0.003);
      std::lock_guard<std::mutex> g(post_m);
      auto lk = loop.lock();
      MonoGazeController* cur = loop.controller();
      MonoGazeController* next = cur == &a ? &b : &a;
      next->set_state({cur->to_motors(cur->measured_q()), MV::Zero(), Transform::identity()});
      next->activate();
      loop.set_controller(next);
      swaps.fetch_add(1);
    }
  });
  std::vector<Out> buf(64);
  long outputs = 0, torn = 0, backwards = 0, timeouts = 0, restored = 0, batches = 0;
  std::uint64_t last_tick = 0, last_seq = 0, last_gen = 0;
  const double end = Loop::now() + seconds;
  for (bool stopped = false;;) {
    if (!stopped && Loop::now() >= end) {
      done = true;
      robot.join();
      commander.join();
      host.join();
      loop.stop();
      stopped = true;
    }
    const std::size_t k = loop.take(buf.data(), buf.size(), stopped ? 0.0 : 0.01);
    if (stopped && k == 0) break;
    if (++batches % 100 == 1 && !stopped) {  // a slow consumer: the ring (64) overflows, on any machine's speed
      const std::uint64_t t0 = loop.ticks();
      const double give_up = Loop::now() + 2.0;
      while (loop.ticks() < t0 + 2 * 64 && Loop::now() < give_up) sleep_s(0.005);
    }
    for (std::size_t i = 0; i < k; ++i) {
      const Out& x = buf[i];
      ++outputs;
      if (x.seq > 0 && (x.q - posture(x.seq)).norm() != 0.0) ++torn;
      if (x.seq > 0 && x.stamp != double(x.seq)) ++torn;
      if (x.tick <= last_tick || x.seq < last_seq || x.generation < last_gen) ++backwards;
      if (!x.q_ref.allFinite()) ++torn;
      timeouts += x.comm_timeout;
      restored += x.comm_restored;
      last_tick = x.tick;
      last_seq = x.seq;
      last_gen = x.generation;
    }
  }
  CHECK_MSG(torn == 0 && backwards == 0, "stress: %ld torn, %ld out of order", torn, backwards);
  CHECK_MSG(outputs > 0 && swaps.load() > 0 && posted.load() > 0, "stress: %ld outputs, %ld swaps, %ld posted", outputs,
            swaps.load(), posted.load());
  CHECK(loop.dropped() > 0);
  CHECK_MSG(std::uint64_t(outputs) + loop.dropped() == loop.ticks(), "stress: %ld outputs + %llu dropped != %llu ticks", outputs,
            (unsigned long long)loop.dropped(), (unsigned long long)loop.ticks());
  std::printf("stress %.1f s: %llu ticks, %ld outputs taken (%llu dropped by the full ring), %ld controller swaps, %ld commands "
              "posted, %ld silences, %ld returns, 0 torn\n",
              seconds, (unsigned long long)loop.ticks(), outputs, (unsigned long long)loop.dropped(), swaps.load(),
              posted.load(), timeouts, restored);
}

// 6. A late state (stale_after): the robot's states stop for 25 ms and come back. With stale_after
// the loop does not tick the newest state again once it is that old: no tick in the gap after
// stale_after, the late state ticked at its arrival with the measured period, not an overrun. Off
// (+inf), the gap is ticked at the rate (the ticks a controller's jump check then counts against).
static void late_state(bool on) {
  const char* kind = on ? "stale_after 5 ms" : "stale_after off";
  const HeadModel h = icub();
  MonoGazeController c(h);
  c.look_at_point(Vec3(-1.0, 0.1, 0.4));
  Loop::Options o;
  o.rate = 1000.0;
  o.comm_timeout = 0.1;
  o.ring = 4096;
  if (on) o.stale_after = 0.005;
  Loop loop(&c, o);
  Consumer cons(loop, 20000, nullptr);
  loop.start();
  {
    Robot robot(loop, 1000.0);
    sleep_s(0.2);
    robot.feeding = false;
    sleep_s(0.025);
    const double gap_from = robot.last.load();
    robot.feeding = true;
    sleep_s(0.05);
    const std::vector<Out> all = cons.since(0);
    long in_gap = 0;
    const Out* back = nullptr;
    for (const Out& x : all) {
      if (x.time > gap_from + 0.0065 && x.time < gap_from + 0.024 && !x.fresh) ++in_gap;  // 5 ms + 1.5 periods on
      if (back == nullptr && x.fresh && x.arrival > gap_from + 0.02) back = &x;
    }
    CHECK_MSG(back != nullptr, "%s: the late state was never ticked", kind);
    if (on) {
      if (g_timing) CHECK_MSG(in_gap == 0, "%s: %ld ticks of a stale state in the gap", kind, in_gap);
      if (back != nullptr) {
        if (g_timing) CHECK_MSG(back->period > 0.015, "%s: the late state's tick had period %.4f s", kind, back->period);
        CHECK_MSG(!back->overrun, "%s: the wait for the late state counted as an overrun", kind);
      }
    } else if (g_timing) {
      CHECK_MSG(in_gap > 10, "%s: only %ld ticks in the gap (the floor should tick on)", kind, in_gap);
    }
    CHECK_MSG(c.state() == ControllerState::Active, "%s: the controller left active", kind);
    std::printf("%s: %ld ticks of the stale state in the 25 ms gap; the late state ticked with period %.4f s%s\n", kind,
                in_gap, back ? back->period : NAN, back && back->overrun ? " (an overrun)" : "");
  }
  loop.stop();
}

static void bad_options() {
  const HeadModel h = icub();
  MonoGazeController c(h);
  int thrown = 0;
  for (int k = 0; k < 4; ++k) {
    Loop::Options o;
    if (k == 0) o.rate = 0.0;
    if (k == 1) o.comm_timeout = NAN;
    if (k == 2) o.ring = 1;
    try {
      Loop l(k == 3 ? nullptr : &c, o);
    } catch (const std::invalid_argument&) {
      ++thrown;
    }
  }
  CHECK(thrown == 4);
}

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 2.0;
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "seconds must be > 0\n");
    return 2;
  }
  g_timing = !(argc > 2 && std::strcmp(argv[2], "tsan") == 0);
  bad_options();
  rate_and_silence(false, false);
  rate_and_silence(true, true);
  late_state(true);
  late_state(false);
  stress(seconds);
  return check::finish("test_tick_loop");
}
