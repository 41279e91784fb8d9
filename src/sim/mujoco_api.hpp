// gazectl simulator: the MuJoCo C functions the C++ MuJoCo plant (sim/mujoco_plant.hpp) calls, as a
// table of function pointers, and where they come from:
//   MujocoApi::linked()      the functions of a libmujoco this program links (C++ tests, examples;
//                            define GAZECTL_MUJOCO_LINKED before including this header);
//   MujocoApi::open(path)    the functions of the libmujoco at `path`, loaded at run time (dlopen):
//                            the Python module does this with the `mujoco` wheel's own library, so
//                            that gazectl._sim imports without MuJoCo and links nothing of it.
// Both refuse a library whose version (mj_version()) is not the one of the headers compiled against
// (mjVERSION_HEADER): the plant reads mjModel / mjData fields, whose layout is the headers'. The
// error says both versions and what to do; nothing of the library but mj_version is called first.
#pragma once

#include <mujoco/mujoco.h>

#include <stdexcept>
#include <string>
#include <type_traits>

#if !defined(_WIN32)
#include <dlfcn.h>
#endif

namespace gazectl::sim {

// "4.2.0" for 4002000 (MuJoCo's versions are major * 1e6 + minor * 1e3 + patch since 3.0).
inline std::string mujoco_version_text(int v) {
  return std::to_string(v / 1000000) + "." + std::to_string(v / 1000 % 1000) + "." + std::to_string(v % 1000);
}

struct MujocoApi {
  int (*version)() = nullptr;
  void (*default_vfs)(mjVFS*) = nullptr;
  int (*add_buffer_vfs)(mjVFS*, const char*, const void*, int) = nullptr;
  void (*delete_vfs)(mjVFS*) = nullptr;
  mjModel* (*load_xml)(const char*, const mjVFS*, char*, int) = nullptr;
  void (*delete_model)(mjModel*) = nullptr;
  mjData* (*make_data)(const mjModel*) = nullptr;
  void (*delete_data)(mjData*) = nullptr;
  void (*reset_data)(const mjModel*, mjData*) = nullptr;
  void (*forward)(const mjModel*, mjData*) = nullptr;
  void (*step)(const mjModel*, mjData*) = nullptr;
#if mjVERSION_HEADER >= 4000000
  void (*full_m)(const mjModel*, const mjData*, mjtNum*) = nullptr;  // MuJoCo >= 4: mj_fullM(m, d, dst)
#else
  void (*full_m)(const mjModel*, mjtNum*, const mjtNum*) = nullptr;  // 3.x: mj_fullM(m, dst, qM)
#endif

  bool complete() const noexcept {
    return version && default_vfs && add_buffer_vfs && delete_vfs && load_xml && delete_model && make_data &&
           delete_data && reset_data && forward && step && full_m;
  }

  // The refusal of a library of another version than the headers'.
  static void check_version(int library, const std::string& where) {
    if (library == mjVERSION_HEADER) return;
    throw std::runtime_error("MuJoCo version mismatch: gazectl's C++ MuJoCo plant was compiled against MuJoCo " +
                             mujoco_version_text(mjVERSION_HEADER) + " (its headers), but the library " + where +
                             " is MuJoCo " + mujoco_version_text(library) +
                             ". Install the matching MuJoCo (pip install mujoco==" +
                             mujoco_version_text(mjVERSION_HEADER) +
                             ") or rebuild gazectl against the installed one (pip install --no-build-isolation "
                             "--force-reinstall --no-deps <gazectl source>, with scikit-build-core, nanobind, "
                             "cmeel-eigen and pin installed); the Python MuJoCo plant (engine='python') works with "
                             "any MuJoCo.");
  }

#if defined(GAZECTL_MUJOCO_LINKED)
  static MujocoApi linked() {
    MujocoApi a;
    a.version = &mj_version;
    a.default_vfs = &mj_defaultVFS;
    a.add_buffer_vfs = &mj_addBufferVFS;
    a.delete_vfs = &mj_deleteVFS;
    a.load_xml = &mj_loadXML;
    a.delete_model = &mj_deleteModel;
    a.make_data = &mj_makeData;
    a.delete_data = &mj_deleteData;
    a.reset_data = &mj_resetData;
    a.forward = &mj_forward;
    a.step = &mj_step;
    a.full_m = &mj_fullM;
    check_version(a.version(), "linked");
    return a;
  }
#endif

#if !defined(_WIN32)
  // Loads the library at `path` (RTLD_NOW | RTLD_LOCAL; a library already loaded from that path,
  // e.g. by the `mujoco` Python package, is the same one) and its functions. The handle is kept for
  // the life of the process. Throws std::runtime_error: the library cannot be loaded, lacks one of
  // the functions, or is of another version than the headers.
  static MujocoApi open(const std::string& path) {
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      const char* e = dlerror();
      throw std::runtime_error("cannot load MuJoCo's library " + path + ": " + (e ? e : "unknown error"));
    }
    MujocoApi a;
    auto sym = [&](auto* fn, const char* name) {
      void* p = dlsym(h, name);
      if (p == nullptr) throw std::runtime_error("MuJoCo's library " + path + " has no function " + name);
      *fn = reinterpret_cast<std::remove_pointer_t<decltype(fn)>>(p);
    };
    sym(&a.version, "mj_version");
    check_version(a.version(), "loaded from " + path);
    sym(&a.default_vfs, "mj_defaultVFS");
    sym(&a.add_buffer_vfs, "mj_addBufferVFS");
    sym(&a.delete_vfs, "mj_deleteVFS");
    sym(&a.load_xml, "mj_loadXML");
    sym(&a.delete_model, "mj_deleteModel");
    sym(&a.make_data, "mj_makeData");
    sym(&a.delete_data, "mj_deleteData");
    sym(&a.reset_data, "mj_resetData");
    sym(&a.forward, "mj_forward");
    sym(&a.step, "mj_step");
    sym(&a.full_m, "mj_fullM");
    return a;
  }
#endif

  // The model compiled from MJCF text (`file`: its name in MuJoCo's virtual file system); `who`
  // begins the std::invalid_argument thrown when MuJoCo cannot take or compile it. The caller owns
  // the model (delete_model).
  mjModel* load_mjcf(const std::string& mjcf, const char* file, const char* who) const {
    mjVFS vfs;
    default_vfs(&vfs);
    if (add_buffer_vfs(&vfs, file, mjcf.data(), static_cast<int>(mjcf.size())) != 0) {
      delete_vfs(&vfs);
      throw std::invalid_argument(std::string(who) + ": MuJoCo could not take the MJCF text");
    }
    char err[1024] = "";
    mjModel* model = load_xml(file, &vfs, err, sizeof err);
    delete_vfs(&vfs);
    if (model == nullptr) throw std::invalid_argument(std::string(who) + ": MuJoCo could not compile the MJCF: " + err);
    return model;
  }
};

}  // namespace gazectl::sim
