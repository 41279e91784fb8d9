// gazectl's Python bindings (_core, _sim): a NumPy array that owns a fresh C++ buffer.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <initializer_list>

namespace gazectl_py {

// A zero-filled NumPy array of `shape`, freed with the array; `*data` points at its buffer.
template <typename T>
nanobind::ndarray<nanobind::numpy, T> new_array(std::initializer_list<size_t> shape, T** data) {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  T* buf = new T[n > 0 ? n : 1]();
  nanobind::capsule owner(buf, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  *data = buf;
  return nanobind::ndarray<nanobind::numpy, T>(buf, shape.size(), shape.begin(), owner);
}

}  // namespace gazectl_py
