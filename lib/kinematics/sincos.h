// SPDX-License-Identifier: Apache-2.0
// File: kinematics/sincos.h
//
// SinCos: sine and cosine of one angle together, for the hot loops (FK, Jacobian, IK). glibc's
// sincos spends most of its time saving and restoring the floating-point environment; this one
// does a Cody-Waite reduction by pi/2 (pi/2 split in two parts, exact products for |n| < 2^20)
// and evaluates the classic fdlibm minimax kernels on [-pi/4, pi/4]. Accuracy: absolute error
// within 2.3e-16 of std::sin / std::cos for |angle| <= 1e5 (tests/math); larger or non-finite
// angles go to libm.

#ifndef KINEMATICS_SINCOS_H_
#define KINEMATICS_SINCOS_H_

#include <cmath>
#include <cstdint>
#include <cstring>

namespace kin {

inline void SinCos(double angle, double* sin_out, double* cos_out) {
  if (!(std::abs(angle) <= 1e5)) {  // also catches NaN
    *sin_out = std::sin(angle);
    *cos_out = std::cos(angle);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPio2Lo = 6.07710050650619224932e-11;  // pi/2 - kPio2Hi
  // Round to the nearest integer without libm (nearbyint is a call on baseline x86-64): adding
  // 1.5 * 2^52 leaves the integer part in the low mantissa bits; the quadrant is their low 2 bits.
  constexpr double kShift = 0x1.8p52;
  const double shifted = angle * kTwoOverPi + kShift;
  const double n = shifted - kShift;
  uint64_t shifted_bits;
  std::memcpy(&shifted_bits, &shifted, sizeof shifted_bits);
  const uint64_t quadrant = shifted_bits & 3;
  const double r = (angle - n * kPio2Hi) - n * kPio2Lo;
  const double z = r * r;
  // fdlibm __kernel_sin / __kernel_cos coefficients (minimax on [-pi/4, pi/4]).
  const double sp =
      z * (8.33333333332248946124e-03 +
           z * (-1.98412698298579493134e-04 +
                z * (2.75573137070700676789e-06 +
                     z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
  const double s = r + r * z * (-1.66666666666666324348e-01 + sp);
  const double cp =
      z * (4.16666666666666019037e-02 +
           z * (-1.38888888888741095749e-03 +
                z * (2.48015872894767294178e-05 +
                     z * (-2.75573143513906633035e-07 +
                          z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  const double c = w + (((1.0 - w) - hz) + z * cp);
  // Quadrant without branches (random angles would mispredict a switch): odd quadrants swap
  // sin and cos; sin is negative in quadrants 2, 3 and cos in 1, 2 (sign bits flipped by xor).
  const bool odd = quadrant & 1;
  const double sin_r = odd ? c : s;
  const double cos_r = odd ? s : c;
  uint64_t sin_bits, cos_bits;
  std::memcpy(&sin_bits, &sin_r, sizeof sin_bits);
  std::memcpy(&cos_bits, &cos_r, sizeof cos_bits);
  sin_bits ^= (quadrant >> 1) << 63;
  cos_bits ^= ((quadrant + 1) >> 1 & 1) << 63;
  std::memcpy(sin_out, &sin_bits, sizeof sin_bits);
  std::memcpy(cos_out, &cos_bits, sizeof cos_bits);
}

}  // namespace kin

#endif  // KINEMATICS_SINCOS_H_
