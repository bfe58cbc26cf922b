// Small fixed-size vectors and the triangle that flows through the mesh readers and writers.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace grain {

/// A 3-vector of T with the arithmetic geometry code needs; plain aggregate, trivially copyable.
template <class T>
struct Vec3 {
  T x = 0, y = 0, z = 0;

  constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr const T& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3 operator*(Vec3 a, T s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3 operator*(T s, Vec3 a) { return a * s; }
  friend constexpr Vec3 operator/(Vec3 a, T s) { return {a.x / s, a.y / s, a.z / s}; }
  friend constexpr bool operator==(Vec3 a, Vec3 b) = default;
  constexpr Vec3& operator+=(Vec3 b) { return *this = *this + b; }
  constexpr Vec3& operator-=(Vec3 b) { return *this = *this - b; }
};

using Vec3f = Vec3<float>;
using Vec3d = Vec3<double>;

template <class T>
constexpr T dot(Vec3<T> a, Vec3<T> b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
constexpr Vec3<T> cross(Vec3<T> a, Vec3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
T norm(Vec3<T> a) {
  return std::sqrt(dot(a, a));
}
/// a / |a|, or the zero vector when |a| is zero.
template <class T>
Vec3<T> normalized(Vec3<T> a) {
  const T n = norm(a);
  return n > T(0) ? a / n : Vec3<T>{};
}
template <class To, class From>
constexpr Vec3<To> vec_cast(Vec3<From> a) {
  return {static_cast<To>(a.x), static_cast<To>(a.y), static_cast<To>(a.z)};
}
template <class T>
constexpr Vec3<T> component_min(Vec3<T> a, Vec3<T> b) {
  return {a.x < b.x ? a.x : b.x, a.y < b.y ? a.y : b.y, a.z < b.z ? a.z : b.z};
}
template <class T>
constexpr Vec3<T> component_max(Vec3<T> a, Vec3<T> b) {
  return {a.x > b.x ? a.x : b.x, a.y > b.y ? a.y : b.y, a.z > b.z ? a.z : b.z};
}

/// One triangle of a soup: three corner positions in mm, counter-clockwise seen from outside.
struct Triangle {
  std::array<Vec3f, 3> v;
  friend constexpr bool operator==(const Triangle&, const Triangle&) = default;
};

/// Unit normal of a triangle by the right-hand rule (double precision), zero for a degenerate one.
Vec3d triangle_normal(const Triangle& t);
/// Area of a triangle in mm², computed in double precision.
double triangle_area(const Triangle& t);
/// True when all nine coordinates are finite.
bool is_finite(const Triangle& t);

}  // namespace grain
