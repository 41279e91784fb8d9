// Python bindings of the gazectl C++ core. Bindings only: every algorithm lives in include/gazectl.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "gazectl/control.hpp"
#include "gazectl/gazectl.hpp"
#include "ndarray_out.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using gazectl::HeadModel;
using gazectl::Mat3;
using gazectl::Mat4;
using gazectl::Transform;
using gazectl::Vec3;

namespace {

template <typename T, size_t... Shape>
using In = nb::ndarray<const T, nb::shape<Shape...>, nb::c_contig, nb::device::cpu>;
using InMat4 = nb::ndarray<const double, nb::shape<4, 4>, nb::c_contig, nb::device::cpu>;
using InVec3 = nb::ndarray<const double, nb::shape<3>, nb::c_contig, nb::device::cpu>;
using InN3 = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using InAny = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

using gazectl_py::new_array;

nb::ndarray<nb::numpy, double> mat4_out(const Transform& T) {
  double* d;
  auto a = new_array<double>({4, 4}, &d);
  const Mat4 H = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) d[4 * r + c] = H(r, c);
  return a;
}

nb::ndarray<nb::numpy, double> vec_out(const double* v, size_t n) {
  double* d;
  auto a = new_array<double>({n}, &d);
  std::copy(v, v + n, d);
  return a;
}

nb::ndarray<nb::numpy, double> mat3_out(const Mat3& M) {
  double* d;
  auto a = new_array<double>({3, 3}, &d);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d[3 * r + c] = M(r, c);
  return a;
}

Transform transform_in_matrix(const Mat4& H, const char* field) {
  for (int c = 0; c < 3; ++c)
    if (H(3, c) != 0.0) throw std::invalid_argument(std::string(field) + ": last row must be [0, 0, 0, 1]");
  if (H(3, 3) != 1.0) throw std::invalid_argument(std::string(field) + ": last row must be [0, 0, 0, 1]");
  return Transform::from_matrix(H);
}

Transform transform_in(const InMat4& a, const char* field) {
  Mat4 H;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) H(r, c) = a(r, c);
  return transform_in_matrix(H, field);
}

// Joint i of a model built from arrays: placements (n, 4, 4), axes (n, 3), limits (n, 4: lower,
// upper, velocity, effort), masses (n), coms (n, 3), inertias (n, 3, 3).
template <class P, class A, class L, class M, class C, class I>
void joint_from_arrays(gazectl::Joint* j, size_t i, const P& placements, const A& axes, const L& limits, const M& masses,
                       const C& coms, const I& inertias, const std::string& field) {
  Mat4 H;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) H(r, c) = placements(i, r, c);
  j->placement = transform_in_matrix(H, field.c_str());
  j->axis = Vec3(axes(i, 0), axes(i, 1), axes(i, 2));
  j->lower = limits(i, 0);
  j->upper = limits(i, 1);
  j->velocity_limit = limits(i, 2);
  j->effort_limit = limits(i, 3);
  j->link.mass = masses(i);
  j->link.com = Vec3(coms(i, 0), coms(i, 1), coms(i, 2));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) j->link.inertia(r, c) = inertias(i, r, c);
}

gazectl::Eye eye_side(const std::string& eye) {
  if (eye == "right") return gazectl::Eye::Right;
  if (eye == "left") return gazectl::Eye::Left;
  throw std::invalid_argument("eye must be 'right' or 'left', got '" + eye + "'");
}

gazectl::NeckOptions neck_options(int rule, double roll, int passes,
                                  const std::optional<nb::ndarray<const double, nb::shape<3>, nb::c_contig, nb::device::cpu>>& up =
                                      std::nullopt) {
  gazectl::NeckOptions o;
  if (up) o.up = Vec3((*up)(0), (*up)(1), (*up)(2));
  if (rule != 0 && rule != 1) throw std::invalid_argument("rule must be 0 (no_side_tilt) or 1 (fixed_roll)");
  o.rule = static_cast<gazectl::NeckRule>(rule);
  o.roll = roll;
  if (passes < 1 || passes > gazectl::kMaxNeckPasses)
    throw std::invalid_argument("passes must be in [1, " + std::to_string(gazectl::kMaxNeckPasses) + "], got " +
                                std::to_string(passes));
  o.passes = passes;
  return o;
}

Vec3 vec3_in(const InVec3& a) { return Vec3(a(0), a(1), a(2)); }

// The measured necks of a batch of n targets: none, one for all (3,), or one per target (n, 3).
struct BatchNecks {
  int mode = 0;  // 0 none, 1 one neck for all, 2 one per target
  const double* data = nullptr;
  BatchNecks(const std::optional<InAny>& neck, size_t n) {
    if (!neck) return;
    if (neck->ndim() == 1 && neck->shape(0) == 3)
      mode = 1;
    else if (neck->ndim() == 2 && neck->shape(0) == n && neck->shape(1) == 3)
      mode = 2;
    else
      throw std::invalid_argument("neck must have shape (3,) or (N, 3) with N = len(targets)");
    data = neck->data();
  }
  // The neck for target i, or nullptr; `nv` is the caller's storage.
  const gazectl::NeckVector* at(size_t i, gazectl::NeckVector* nv) const noexcept {
    if (mode == 0) return nullptr;
    const double* p = data + (mode == 2 ? 3 * i : 0);
    *nv << p[0], p[1], p[2];
    return nv;
  }
};

// A pool of worker threads for the batch IK, created on first use (and grown when a call asks for
// more threads), reused by every later call, and joined at exit. One batch runs at a time (a second
// caller waits); the calling thread works on the first chunk itself. A forked child (whose copy of
// the pool has no threads) starts a pool of its own.
class ThreadPool {
 public:
  using Fn = void (*)(void*, size_t, size_t);

  static ThreadPool& instance() {
    static Holder holder;
    const pid_t pid = getpid();
    if (holder.pool == nullptr || holder.pid != pid) {  // first use, or a forked child: the old pool's
      holder.pool = new ThreadPool;                      // threads do not exist here (left unfreed)
      holder.pid = pid;
    }
    return *holder.pool;
  }

  // fn(ctx, begin, end) over [0, n) in `chunks` contiguous chunks, chunk 0 on the calling thread.
  void run(int chunks, size_t n, Fn fn, void* ctx) {
    std::lock_guard<std::mutex> one_batch(run_mutex_);
    const size_t chunk = (n + chunks - 1) / chunks;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      while (static_cast<int>(workers_.size()) < chunks - 1) {
        const int idx = static_cast<int>(workers_.size());
        workers_.emplace_back([this, idx, g = generation_] { loop(idx, g); });
      }
      fn_ = fn;
      ctx_ = ctx;
      n_ = n;
      chunk_ = chunk;
      chunks_ = chunks;
      pending_ = chunks - 1;
      ++generation_;
    }
    wake_.notify_all();
    fn(ctx, 0, std::min(n, chunk));
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
  }

  size_t size() const noexcept { return workers_.size(); }

  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  struct Holder {
    ThreadPool* pool = nullptr;
    pid_t pid = 0;
    ~Holder() {
      if (pool != nullptr && pid == getpid()) delete pool;  // at exit: stop and join the workers
    }
  };

  // Worker idx runs chunk idx + 1 of every batch that has that many chunks.
  void loop(int idx, std::uint64_t seen) {
    for (;;) {
      Fn fn;
      void* ctx;
      size_t b, e;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (idx + 1 >= chunks_) continue;  // not needed for this batch
        fn = fn_;
        ctx = ctx_;
        b = std::min(n_, (idx + 1) * chunk_);
        e = std::min(n_, b + chunk_);
      }
      if (b < e) fn(ctx, b, e);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --pending_;
      }
      done_.notify_one();
    }
  }

  std::mutex run_mutex_, mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  std::uint64_t generation_ = 0;
  Fn fn_ = nullptr;
  void* ctx_ = nullptr;
  size_t n_ = 0, chunk_ = 0;
  int chunks_ = 0, pending_ = 0;
  bool stop_ = false;
};

// work(begin, end) over [0, n), split into contiguous chunks on `threads` threads (0: every core;
// batches below 4096 run on the calling thread) of the reusable pool, with the GIL released. Each
// chunk runs a copy of `work` on its own thread's stack, so what it captures by value (options,
// pointers, sizes) is read from there. Read in place on the calling thread's stack, it slowed the
// other threads on every item, most likely through cache lines shared with what the calling thread
// writes while it runs its own chunk (bench_batch, 2 cores: the 2-thread solve_batch at 1.25-1.45x
// the 1-thread rate, two separate 1-thread batches on two threads at 1.8-1.9x; with the copies,
// 1.8-1.9x). Capture by value what every item reads, by reference only the model.
template <typename Work>
void parallel_for(size_t n, int threads, Work&& work) {
  nb::gil_scoped_release release;
  int nt = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (n < 4096) nt = 1;
  nt = std::min(nt, 256);
  if (nt <= 1) {
    work(size_t{0}, n);
    return;
  }
  using W = std::remove_reference_t<Work>;
  ThreadPool::instance().run(nt, n,
                             [](void* c, size_t b, size_t e) {
                               W local(*static_cast<W*>(c));
                               local(b, e);
                             },
                             const_cast<void*>(static_cast<const void*>(&work)));
}

// The one-eye solve toward a point or a direction, with or without a measured neck.
gazectl::GazeResult solve_one(const HeadModel& h, const Vec3& t, const gazectl::NeckVector* neck, bool direction,
                              const gazectl::NeckOptions& o) noexcept {
  if (direction) return neck ? gazectl::solve_direction(h, t, *neck, o) : gazectl::solve_direction(h, t, o);
  return neck ? gazectl::solve(h, t, *neck, o) : gazectl::solve(h, t, o);
}

gazectl::StereoResult solve_two(const gazectl::StereoHead& s, const Vec3& t, const gazectl::NeckVector* neck,
                                bool direction, const gazectl::NeckOptions& o) noexcept {
  if (direction) return neck ? gazectl::solve_stereo_direction(s, t, *neck, o) : gazectl::solve_stereo_direction(s, t, o);
  return neck ? gazectl::solve_stereo(s, t, *neck, o) : gazectl::solve_stereo(s, t, o);
}

}  // namespace

void bind_controller(nb::module_& m);  // _control.cpp
void bind_dynamics(nb::module_& m);    // _dynamics.cpp
void bind_tick_loop(nb::module_& m);   // _tick_loop.cpp

NB_MODULE(_core, m) {
  m.doc() = "gazectl C++ core (bindings only)";
  m.attr("NUM_JOINTS") = gazectl::kJoints;
  m.attr("DEFAULT_NECK_PASSES") = gazectl::kDefaultNeckPasses;
  m.attr("MAX_NECK_PASSES") = gazectl::kMaxNeckPasses;
  m.attr("UNDEFINED_ERROR") = gazectl::kUndefinedError;
  m.attr("GEOMETRIC_TOLERANCE") = gazectl::kGeomTol;  // [m] / [rad] (types.hpp)

  nb::class_<HeadModel>(m, "HeadModel")
      .def_ro("name", &HeadModel::name)
      .def_prop_ro("eye_side", [](const HeadModel& h) { return std::string(gazectl::eye_name(h.eye_side)); })
      .def_prop_ro("finalized", &HeadModel::finalized)
      .def_ro("provenance", &HeadModel::provenance)
      .def_ro("head_radius", &HeadModel::head_radius)
      .def("up", [](const HeadModel& h) { return vec_out(h.up.data(), 3); })
      .def("lower", [](const HeadModel& h) { return vec_out(h.lower().data(), gazectl::kJoints); })
      .def("upper", [](const HeadModel& h) { return vec_out(h.upper().data(), gazectl::kJoints); })
      .def("velocity_limit",
                   [](const HeadModel& h) {
                     double v[gazectl::kJoints];
                     for (int i = 0; i < gazectl::kJoints; ++i) v[i] = h.joints[i].velocity_limit;
                     return vec_out(v, gazectl::kJoints);
                   })
      .def("effort_limit",
                   [](const HeadModel& h) {
                     double v[gazectl::kJoints];
                     for (int i = 0; i < gazectl::kJoints; ++i) v[i] = h.joints[i].effort_limit;
                     return vec_out(v, gazectl::kJoints);
                   })
      .def("armature",
                   [](const HeadModel& h) {
                     double v[gazectl::kJoints];
                     for (int i = 0; i < gazectl::kJoints; ++i) v[i] = h.joints[i].armature;
                     return vec_out(v, gazectl::kJoints);
                   })
      .def("placement", [](const HeadModel& h, int i) { return mat4_out(h.joints.at(i).placement); }, "joint"_a)
      .def("axis", [](const HeadModel& h, int i) { return vec_out(h.joints.at(i).axis.data(), 3); }, "joint"_a)
      .def("link_mass", [](const HeadModel& h, int i) { return h.joints.at(i).link.mass; }, "joint"_a)
      .def("link_com", [](const HeadModel& h, int i) { return vec_out(h.joints.at(i).link.com.data(), 3); }, "joint"_a)
      .def("link_inertia", [](const HeadModel& h, int i) { return mat3_out(h.joints.at(i).link.inertia); }, "joint"_a)
      .def("link_estimated", [](const HeadModel& h, int i) { return h.joints.at(i).link.estimated; }, "joint"_a)
      .def("T_pan_eye", [](const HeadModel& h) { return mat4_out(h.T_pan_eye); })
      .def("T_yaw_head_center", [](const HeadModel& h) { return mat4_out(h.T_yaw_head_center); })
      .def_prop_ro("r_f", [](const HeadModel& h) { return h.ik.h; })
      .def("neck_pivot", [](const HeadModel& h) { return vec_out(h.ik.O0.data(), 3); });

  m.def("icub", [](const std::string& eye) { return gazectl::icub(eye_side(eye)); }, "eye"_a = "right");
  m.def("paper_head", [](const std::string& eye) { return gazectl::paper_head(eye_side(eye)); }, "eye"_a = "right");

  m.def(
      "from_dh",
      [](const InMat4& H0, InAny fixed_rows, InAny fixed_angles, InAny rows, const std::string& name) {
        gazectl::DhTable t;
        t.H0 = transform_in(H0, "H0");
        if (fixed_rows.size() > 0 && (fixed_rows.ndim() != 2 || fixed_rows.shape(1) != 4))
          throw std::invalid_argument("fixed_rows must have shape (k, 4): a, d, alpha, offset");
        const size_t k = fixed_rows.size() > 0 ? fixed_rows.shape(0) : 0;
        if (fixed_angles.size() != k)
          throw std::invalid_argument("fixed_angles must hold one angle per fixed row (" + std::to_string(k) + ")");
        for (size_t i = 0; i < k; ++i) {
          const double* r = fixed_rows.data() + 4 * i;
          t.fixed_rows.push_back(gazectl::DhRow{r[0], r[1], r[2], r[3], 0.0, 0.0});
          t.fixed_angles.push_back(fixed_angles.data()[i]);
        }
        if (rows.ndim() != 2 || rows.shape(0) != 5 || rows.shape(1) != 6)
          throw std::invalid_argument(
              "rows must have shape (5, 6): a, d, alpha, offset, lower, upper for neck pitch, roll, yaw, eye tilt, pan");
        for (int i = 0; i < 5; ++i) {
          const double* r = rows.data() + 6 * i;
          t.rows[i] = gazectl::DhRow{r[0], r[1], r[2], r[3], r[4], r[5]};
        }
        return gazectl::from_dh(t, name);
      },
      "H0"_a, "fixed_rows"_a, "fixed_angles"_a, "rows"_a, "name"_a = "dh");

  // A model from its parts (validated by finalize, which raises ValueError naming the field).
  m.def(
      "make_model",
      [](const std::string& name, const std::string& eye_side_name, nb::ndarray<const double, nb::shape<5, 4, 4>, nb::c_contig, nb::device::cpu> placements,
         nb::ndarray<const double, nb::shape<5, 3>, nb::c_contig, nb::device::cpu> axes,
         nb::ndarray<const double, nb::shape<5, 4>, nb::c_contig, nb::device::cpu> limits,
         nb::ndarray<const double, nb::shape<5>, nb::c_contig, nb::device::cpu> masses,
         nb::ndarray<const double, nb::shape<5, 3>, nb::c_contig, nb::device::cpu> coms,
         nb::ndarray<const double, nb::shape<5, 3, 3>, nb::c_contig, nb::device::cpu> inertias,
         nb::ndarray<const bool, nb::shape<5>, nb::c_contig, nb::device::cpu> estimated, const InMat4& T_pan_eye,
         const InMat4& T_yaw_head_center, const InVec3& up, double head_radius, const std::string& provenance,
         nb::ndarray<const double, nb::shape<5>, nb::c_contig, nb::device::cpu> armature) {
        HeadModel h;
        h.name = name;
        h.eye_side = eye_side(eye_side_name);
        for (int i = 0; i < 5; ++i) {
          joint_from_arrays(&h.joints[i], i, placements, axes, limits, masses, coms, inertias,
                            "placements[" + std::to_string(i) + "]");
          h.joints[i].link.estimated = estimated(i);
          h.joints[i].armature = armature(i);
        }
        h.T_pan_eye = transform_in(T_pan_eye, "T_pan_eye");
        h.T_yaw_head_center = transform_in(T_yaw_head_center, "T_yaw_head_center");
        h.up = Vec3(up(0), up(1), up(2));
        h.head_radius = head_radius;
        h.provenance = provenance;
        h.finalize();
        return h;
      },
      "name"_a, "eye_side"_a, "placements"_a, "axes"_a, "limits"_a, "masses"_a, "coms"_a, "inertias"_a,
      "estimated"_a, "T_pan_eye"_a, "T_yaw_head_center"_a, "up"_a, "head_radius"_a, "provenance"_a, "armature"_a);

  m.def(
      "fk",
      [](const HeadModel& h, In<double, 5> q) {
        gazectl::JointVector qv;
        for (int i = 0; i < 5; ++i) qv[i] = q(i);
        const gazectl::Frames f = gazectl::fk(h, qv);
        nb::dict out;
        for (int i = 0; i < gazectl::kJoints; ++i) out[gazectl::joint_name(i)] = mat4_out(f.link[i]);
        out["eye"] = mat4_out(f.eye);
        out["head_center"] = mat4_out(f.head_center);
        return out;
      },
      "model"_a, "q"_a);

  m.def(
      "fk_batch",
      [](const HeadModel& h, const nb::ndarray<const double, nb::shape<-1, 5>, nb::c_contig, nb::device::cpu>& q,
         const std::string& frame) {
        int which = -1;  // a link index, or kJoints: eye, kJoints + 1: head centre
        if (frame == "eye") which = gazectl::kJoints;
        else if (frame == "head_center") which = gazectl::kJoints + 1;
        for (int i = 0; i < gazectl::kJoints; ++i)
          if (frame == gazectl::joint_name(i)) which = i;
        if (which < 0) {
          std::string names;
          for (int i = 0; i < gazectl::kJoints; ++i) names += std::string(gazectl::joint_name(i)) + ", ";
          throw std::invalid_argument("frame must be one of [" + names + "eye, head_center], got '" + frame + "'");
        }
        const size_t n = q.shape(0);
        const double* qp = q.data();
        for (size_t i = 0; i < 5 * n; ++i)
          if (!std::isfinite(qp[i]))
            throw std::invalid_argument("q[" + std::to_string(i / 5) + ", " + std::to_string(i % 5) + "] must be finite");
        double* d;
        auto out = new_array<double>({n, 4, 4}, &d);
        {
          nb::gil_scoped_release release;
          for (size_t k = 0; k < n; ++k) {
            gazectl::JointVector qv;
            for (int j = 0; j < 5; ++j) qv[j] = qp[5 * k + j];
            const gazectl::Frames f = gazectl::fk(h, qv);
            const Transform& T = which == gazectl::kJoints ? f.eye
                                 : which == gazectl::kJoints + 1 ? f.head_center : f.link[which];
            const Mat4 H = T.matrix();
            for (int r = 0; r < 4; ++r)
              for (int c = 0; c < 4; ++c) d[16 * k + 4 * r + c] = H(r, c);
          }
        }
        return out;
      },
      "model"_a, "q"_a, "frame"_a,
      "One frame's pose T_base_frame (N, 4, 4) at each of N postures q (N, 5) [rad]: fk(q)[frame], looped in C++.");

  m.def(
      "solve",
      [](const HeadModel& h, const InVec3& target, std::optional<In<double, 3>> neck, int rule, double roll, int passes,
         std::optional<InVec3> up, bool direction) {
        const gazectl::NeckOptions o = neck_options(rule, roll, passes, up);
        gazectl::NeckVector nv;
        if (neck) nv << (*neck)(0), (*neck)(1), (*neck)(2);
        const gazectl::GazeResult r = solve_one(h, vec3_in(target), neck ? &nv : nullptr, direction, o);
        return nb::make_tuple(vec_out(r.q.data(), 5), static_cast<int>(r.status), static_cast<int>(r.limited),
                              r.gaze_error, r.face_error, r.side_tilt);
      },
      "model"_a, "target"_a, "neck"_a = nb::none(), "rule"_a = 0, "roll"_a = 0.0,
      "passes"_a = gazectl::kDefaultNeckPasses, "up"_a = nb::none(), "direction"_a = false,
      "One solve; direction=True: target is a direction (a target at infinity).");

  m.def(
      "solve_batch",
      [](const HeadModel& h, const InN3& targets, std::optional<InAny> neck, int rule, double roll, int passes,
         int threads, std::optional<InVec3> up, bool direction) {
        const gazectl::NeckOptions o = neck_options(rule, roll, passes, up);
        const size_t n = targets.shape(0);
        const BatchNecks necks(neck, n);
        double *q, *ge, *fe, *st;
        std::uint8_t *status, *limited;
        auto Q = new_array<double>({n, 5}, &q);
        auto S = new_array<std::uint8_t>({n}, &status);
        auto L = new_array<std::uint8_t>({n}, &limited);
        auto G = new_array<double>({n}, &ge);
        auto F = new_array<double>({n}, &fe);
        auto T = new_array<double>({n}, &st);
        const double* tp = targets.data();
        parallel_for(n, threads, [=, &h](size_t begin, size_t end) noexcept {
          gazectl::NeckVector nv;
          for (size_t i = begin; i < end; ++i) {
            const gazectl::GazeResult r =
                solve_one(h, Vec3(tp[3 * i], tp[3 * i + 1], tp[3 * i + 2]), necks.at(i, &nv), direction, o);
            for (int j = 0; j < 5; ++j) q[5 * i + j] = r.q[j];
            status[i] = static_cast<std::uint8_t>(r.status);
            limited[i] = r.limited;
            ge[i] = r.gaze_error;
            fe[i] = r.face_error;
            st[i] = r.side_tilt;
          }
        });
        return nb::make_tuple(Q, S, L, G, F, T);
      },
      "model"_a, "targets"_a, "neck"_a = nb::none(), "rule"_a = 0, "roll"_a = 0.0,
      "passes"_a = gazectl::kDefaultNeckPasses, "threads"_a = 0, "up"_a = nb::none(), "direction"_a = false);

  m.def("thread_pool_size", []() { return ThreadPool::instance().size(); },
        "Worker threads the batch IK's pool holds (created once, reused by every batch call).");

  m.def(
      "neck_ik",
      [](const HeadModel& h, const InVec3& target, int rule, double roll, int passes, std::optional<InVec3> up) {
        const gazectl::NeckSolution s = gazectl::neck_ik(h, vec3_in(target), neck_options(rule, roll, passes, up));
        return nb::make_tuple(vec_out(s.q.data(), 3), static_cast<int>(s.status), static_cast<int>(s.limited));
      },
      "model"_a, "target"_a, "rule"_a = 0, "roll"_a = 0.0, "passes"_a = gazectl::kDefaultNeckPasses,
      "up"_a = nb::none());

  m.def(
      "eye_ik",
      [](const HeadModel& h, const InVec3& target, In<double, 3> neck) {
        gazectl::NeckVector nv;
        nv << neck(0), neck(1), neck(2);
        const gazectl::EyeSolution s = gazectl::eye_ik(h, vec3_in(target), nv);
        return nb::make_tuple(vec_out(s.q.data(), 2), static_cast<int>(s.status), static_cast<int>(s.limited),
                              s.gaze_error);
      },
      "model"_a, "target"_a, "neck"_a);

  // The sliding-mode law (include/gazectl/control.hpp): gains validated, inputs must be finite.
  m.def(
      "smc_law",
      [](In<double, 5> q, In<double, 5> qd, In<double, 5> q_des, In<double, 5, 5> M, In<double, 5> bias,
         In<double, 5> effort_limit, In<double, 3> neck, In<double, 3> eye, int switching,
         std::optional<In<double, 5>> qd_des, std::optional<In<double, 5>> qdd_des) {
        if (switching < 0 || switching > 2)
          throw std::invalid_argument("switch must be 0 (sign), 1 (sat) or 2 (paper), got " + std::to_string(switching));
        gazectl::SmcParams p;
        p.neck = gazectl::SmcGains{neck(0), neck(1), neck(2)};
        p.eye = gazectl::SmcGains{eye(0), eye(1), eye(2)};
        p.switching = static_cast<gazectl::SwitchFunction>(switching);
        gazectl::validate(p);
        auto v5 = [](const In<double, 5>& a) {
          gazectl::JointVector v;
          for (int i = 0; i < 5; ++i) v[i] = a(i);
          return v;
        };
        gazectl::JointMatrix Mm;
        for (int r = 0; r < 5; ++r)
          for (int c = 0; c < 5; ++c) Mm(r, c) = M(r, c);
        const gazectl::JointVector lim = v5(effort_limit);
        gazectl::validate_effort_limit(lim);
        gazectl::JointVector vd, ad;
        if (qd_des) vd = v5(*qd_des);
        if (qdd_des) ad = v5(*qdd_des);
        const gazectl::SmcOutput o = gazectl::smc_law(p, v5(q), v5(qd), v5(q_des), Mm, v5(bias), lim,
                                                      qd_des ? &vd : nullptr, qdd_des ? &ad : nullptr);
        if (!o.valid) throw std::invalid_argument("smc_law: q, qd, q_des, M, bias, qd_des and qdd_des must be finite");
        return nb::make_tuple(vec_out(o.tau.data(), 5), vec_out(o.S.data(), 5), static_cast<int>(o.saturated));
      },
      "q"_a, "qd"_a, "q_des"_a, "M"_a, "bias"_a, "effort_limit"_a, "neck"_a, "eye"_a, "switch"_a = 1,
      "qd_des"_a = nb::none(), "qdd_des"_a = nb::none(),
      "The sliding-mode law: (tau [N m] (5,), S [rad/s] (5,), saturated bit mask). neck/eye = (lambda, k, eps).");
  m.attr("DEFAULT_NECK_EPS") = gazectl::kDefaultNeckEps;
  m.attr("DEFAULT_EYE_EPS") = gazectl::kDefaultEyeEps;

  // ---- both eyes -------------------------------------------------------------------------------
  nb::class_<gazectl::StereoHead>(m, "StereoHead")
      .def_ro("right", &gazectl::StereoHead::right)
      .def_ro("left", &gazectl::StereoHead::left)
      .def_ro("version_lower", &gazectl::StereoHead::version_lower)
      .def_ro("version_upper", &gazectl::StereoHead::version_upper)
      .def_ro("vergence_lower", &gazectl::StereoHead::vergence_lower)
      .def_ro("vergence_upper", &gazectl::StereoHead::vergence_upper)
      .def_prop_ro("finalized", &gazectl::StereoHead::finalized);

  m.def("icub_stereo", []() { return gazectl::icub_stereo(); });
  // A stereo head from two one-eye models of the same head (validated by StereoHead::finalize).
  m.def(
      "make_stereo",
      [](const HeadModel& right, const HeadModel& left, double version_lower, double version_upper,
         double vergence_lower, double vergence_upper) {
        gazectl::StereoHead s;
        s.right = right;
        s.left = left;
        s.version_lower = version_lower;
        s.version_upper = version_upper;
        s.vergence_lower = vergence_lower;
        s.vergence_upper = vergence_upper;
        s.finalize();
        return s;
      },
      "right"_a, "left"_a, "version_lower"_a, "version_upper"_a, "vergence_lower"_a, "vergence_upper"_a);

  m.def(
      "stereo_fk",
      [](const gazectl::StereoHead& s, In<double, 6> q) {
        gazectl::StereoVector qv;
        for (int i = 0; i < 6; ++i) qv[i] = q(i);
        const gazectl::Frames fr = gazectl::fk(s.right, s.eye_joints(qv, true));
        const gazectl::Frames fl = gazectl::fk(s.left, s.eye_joints(qv, false));
        nb::dict out;
        for (int i = 0; i < 4; ++i) out[gazectl::joint_name(i)] = mat4_out(fr.link[i]);
        out["eye_pan_right"] = mat4_out(fr.link[gazectl::kEyePan]);
        out["eye_pan_left"] = mat4_out(fl.link[gazectl::kEyePan]);
        out["eye_right"] = mat4_out(fr.eye);
        out["eye_left"] = mat4_out(fl.eye);
        out["head_center"] = mat4_out(fr.head_center);
        return out;
      },
      "stereo"_a, "q"_a);

  m.def(
      "solve_stereo_batch",
      [](const gazectl::StereoHead& s, const InN3& targets, std::optional<InAny> neck, int rule, double roll, int passes,
         std::optional<InVec3> up, int threads, bool direction) {
        const gazectl::NeckOptions o = neck_options(rule, roll, passes, up);
        const size_t n = targets.shape(0);
        const BatchNecks necks(neck, n);
        double *q, *er, *el, *fe, *st, *fx, *fxe;
        std::uint8_t *status, *limited;
        auto Q = new_array<double>({n, 6}, &q);
        auto S = new_array<std::uint8_t>({n}, &status);
        auto L = new_array<std::uint8_t>({n}, &limited);
        auto ER = new_array<double>({n}, &er);
        auto EL = new_array<double>({n}, &el);
        auto F = new_array<double>({n}, &fe);
        auto T = new_array<double>({n}, &st);
        auto FX = new_array<double>({n, 3}, &fx);
        auto FXE = new_array<double>({n}, &fxe);
        const double* tp = targets.data();
        parallel_for(n, threads, [=, &s](size_t begin, size_t end) noexcept {
          gazectl::NeckVector nv;
          for (size_t i = begin; i < end; ++i) {
            const gazectl::StereoResult r =
                solve_two(s, Vec3(tp[3 * i], tp[3 * i + 1], tp[3 * i + 2]), necks.at(i, &nv), direction, o);
            for (int j = 0; j < 6; ++j) q[6 * i + j] = r.q[j];
            status[i] = static_cast<std::uint8_t>(r.status);
            limited[i] = r.limited;
            er[i] = r.gaze_error_right;
            el[i] = r.gaze_error_left;
            fe[i] = r.face_error;
            st[i] = r.side_tilt;
            for (int j = 0; j < 3; ++j) fx[3 * i + j] = r.fixation[j];
            fxe[i] = r.fixation_error;
          }
        });
        nb::dict out;
        out["q"] = Q;
        out["status"] = S;
        out["limited"] = L;
        out["gaze_error_right"] = ER;
        out["gaze_error_left"] = EL;
        out["face_error"] = F;
        out["side_tilt"] = T;
        out["fixation"] = FX;
        out["fixation_error"] = FXE;
        return out;
      },
      "stereo"_a, "targets"_a, "neck"_a = nb::none(), "rule"_a = 0, "roll"_a = 0.0,
      "passes"_a = gazectl::kDefaultNeckPasses, "up"_a = nb::none(), "threads"_a = 0, "direction"_a = false);

  // ---- pan-tilt heads (include/gazectl/pan_tilt.hpp) ----------------------------------------------
  {
    using gazectl::PanTiltHead;
    auto joint_of = [](const PanTiltHead& h, int i) -> const gazectl::Joint& {
      if (i < 0 || i > 1) throw std::invalid_argument("pan-tilt joint index must be 0 (pan) or 1 (tilt)");
      return h.joints[i];
    };
    nb::class_<PanTiltHead>(m, "PanTiltHead")
        .def_ro("name", &PanTiltHead::name)
        .def_ro("provenance", &PanTiltHead::provenance)
        .def_ro("max_optical_skew", &PanTiltHead::max_optical_skew)
        .def_prop_ro("joint_names", [](const PanTiltHead& h) { return nb::make_tuple(h.joint_names[0], h.joint_names[1]); })
        .def("lower", [](const PanTiltHead& h) { return vec_out(h.lower().data(), 2); })
        .def("upper", [](const PanTiltHead& h) { return vec_out(h.upper().data(), 2); })
        .def("velocity_limit", [](const PanTiltHead& h) {
          const double v[2] = {h.joints[0].velocity_limit, h.joints[1].velocity_limit};
          return vec_out(v, 2);
        })
        .def("effort_limit", [](const PanTiltHead& h) {
          const double v[2] = {h.joints[0].effort_limit, h.joints[1].effort_limit};
          return vec_out(v, 2);
        })
        .def("armature", [](const PanTiltHead& h) {
          const double v[2] = {h.joints[0].armature, h.joints[1].armature};
          return vec_out(v, 2);
        })
        .def("placement", [joint_of](const PanTiltHead& h, int i) { return mat4_out(joint_of(h, i).placement); }, "joint"_a)
        .def("axis", [joint_of](const PanTiltHead& h, int i) { return vec_out(joint_of(h, i).axis.data(), 3); }, "joint"_a)
        .def("link_mass", [joint_of](const PanTiltHead& h, int i) { return joint_of(h, i).link.mass; }, "joint"_a)
        .def("link_com", [joint_of](const PanTiltHead& h, int i) { return vec_out(joint_of(h, i).link.com.data(), 3); }, "joint"_a)
        .def("link_inertia", [joint_of](const PanTiltHead& h, int i) { return mat3_out(joint_of(h, i).link.inertia); }, "joint"_a)
        .def("T_tilt_camera", [](const PanTiltHead& h) { return mat4_out(h.T_tilt_camera); })
        .def("optical_axis", [](const PanTiltHead& h) { return vec_out(h.optical_axis.data(), 3); })
        .def("conditions", [](const PanTiltHead& h) {
          nb::dict d;
          d["optical_skew"] = h.ik.optical_skew;
          d["axes_angle"] = h.ik.axes_angle;
          d["axes_distance"] = h.ik.axes_distance;
          d["line_offset"] = h.ik.line_offset;
          return d;
        })
        .def_ro("head_radius", &PanTiltHead::head_radius)
        .def("up", [](const PanTiltHead& h) { return vec_out(h.up.data(), 3); })
        .def("head_center", [](const PanTiltHead& h) { return vec_out(h.ik.head_center.data(), 3); });

    m.def(
        "make_pan_tilt",
        [](const std::string& name, const std::string& pan_name, const std::string& tilt_name,
           nb::ndarray<const double, nb::shape<2, 4, 4>, nb::c_contig, nb::device::cpu> placements,
           nb::ndarray<const double, nb::shape<2, 3>, nb::c_contig, nb::device::cpu> axes,
           nb::ndarray<const double, nb::shape<2, 4>, nb::c_contig, nb::device::cpu> limits,
           nb::ndarray<const double, nb::shape<2>, nb::c_contig, nb::device::cpu> masses,
           nb::ndarray<const double, nb::shape<2, 3>, nb::c_contig, nb::device::cpu> coms,
           nb::ndarray<const double, nb::shape<2, 3, 3>, nb::c_contig, nb::device::cpu> inertias, const InMat4& T_tilt_camera,
           const InVec3& optical_axis, double max_optical_skew, double head_radius, const std::string& provenance,
           const InVec3& up) {
          PanTiltHead h;
          h.name = name;
          h.joint_names = {pan_name, tilt_name};
          for (int i = 0; i < 2; ++i)
            joint_from_arrays(&h.joints[i], i, placements, axes, limits, masses, coms, inertias,
                              i == 0 ? "placements[0] (pan)" : "placements[1] (tilt)");
          h.T_tilt_camera = transform_in(T_tilt_camera, "T_tilt_camera");
          h.optical_axis = vec3_in(optical_axis);
          h.max_optical_skew = max_optical_skew;
          h.head_radius = head_radius;
          h.provenance = provenance;
          h.up = vec3_in(up);
          h.finalize();
          return h;
        },
        "name"_a, "pan_name"_a, "tilt_name"_a, "placements"_a, "axes"_a, "limits"_a, "masses"_a, "coms"_a,
        "inertias"_a, "T_tilt_camera"_a, "optical_axis"_a, "max_optical_skew"_a, "head_radius"_a, "provenance"_a,
        "up"_a);

    m.def(
        "pan_tilt_fk",
        [](const PanTiltHead& h, In<double, 2> q) {
          const gazectl::PanTiltFrames f = gazectl::pan_tilt_fk(h, gazectl::PanTiltVector(q(0), q(1)));
          nb::dict out;
          out["pan"] = mat4_out(f.pan);
          out["tilt"] = mat4_out(f.tilt);
          out["camera"] = mat4_out(f.camera);
          return out;
        },
        "head"_a, "q"_a);

    // N look-ats (points, or directions when `direction`), measured postures none / (2,) / (N, 2).
    m.def(
        "pan_tilt_solve_batch",
        [](const PanTiltHead& h, const InN3& targets, std::optional<InAny> measured, bool direction, int threads) {
          const size_t n = targets.shape(0);
          int mode = 0;
          if (measured) {
            if (measured->ndim() == 1 && measured->shape(0) == 2)
              mode = 1;
            else if (measured->ndim() == 2 && measured->shape(0) == n && measured->shape(1) == 2)
              mode = 2;
            else
              throw std::invalid_argument("measured must have shape (2,) or (N, 2) with N = len(targets)");
          }
          const double* mp = measured ? measured->data() : nullptr;
          double *q, *ge, *dist;
          std::uint8_t *status, *limited;
          std::int8_t* branch;
          auto Q = new_array<double>({n, 2}, &q);
          auto S = new_array<std::uint8_t>({n}, &status);
          auto L = new_array<std::uint8_t>({n}, &limited);
          auto G = new_array<double>({n}, &ge);
          auto D = new_array<double>({n}, &dist);
          auto B = new_array<std::int8_t>({n}, &branch);
          const double* tp = targets.data();
          parallel_for(n, threads, [=, &h](size_t begin, size_t end) noexcept {
            gazectl::PanTiltVector mv;
            for (size_t i = begin; i < end; ++i) {
              const gazectl::PanTiltVector* mq = nullptr;
              if (mode != 0) {
                const double* p = mp + (mode == 2 ? 2 * i : 0);
                mv << p[0], p[1];
                mq = &mv;
              }
              const Vec3 t(tp[3 * i], tp[3 * i + 1], tp[3 * i + 2]);
              const gazectl::PanTiltResult r =
                  direction ? gazectl::detail::solve_pan_tilt_direction_from(h, t, mq) : gazectl::detail::solve_pan_tilt_from(h, t, mq);
              q[2 * i] = r.q[0];
              q[2 * i + 1] = r.q[1];
              status[i] = static_cast<std::uint8_t>(r.status);
              limited[i] = r.limited;
              ge[i] = r.gaze_error;
              dist[i] = r.distance;
              branch[i] = static_cast<std::int8_t>(r.branch);
            }
          });
          return nb::make_tuple(Q, S, L, G, D, B);
        },
        "head"_a, "targets"_a, "measured"_a = nb::none(), "direction"_a = false, "threads"_a = 0);

    m.def(
        "pan_tilt_branches",
        [](const PanTiltHead& h, const InVec3& target, bool direction) {
          const gazectl::PanTiltBranches b = direction ? gazectl::pan_tilt_direction_branches(h, vec3_in(target))
                                                       : gazectl::pan_tilt_branches(h, vec3_in(target));
          double* q;
          auto Q = new_array<double>({2, 2}, &q);
          for (int k = 0; k < 2; ++k) {
            q[2 * k] = b.q[k][0];
            q[2 * k + 1] = b.q[k][1];
          }
          return nb::make_tuple(Q, nb::make_tuple(b.valid[0], b.valid[1]), nb::make_tuple(b.distance[0], b.distance[1]));
        },
        "head"_a, "target"_a, "direction"_a = false);
  }

  // The gaze controller (include/gazectl/controller.hpp): bound in _control.cpp.
  bind_controller(m);
  bind_dynamics(m);
  bind_tick_loop(m);
}
