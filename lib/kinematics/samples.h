// SPDX-License-Identifier: Apache-2.0
// File: kinematics/samples.h
//
// Small skeletons shipped with the library, so that the demo, the server's preloaded set and the
// core tests need no file from outside.

#ifndef KINEMATICS_SAMPLES_H_
#define KINEMATICS_SAMPLES_H_

#include "kinematics/skeleton.h"

namespace kin::samples {

// The lecture's planar 2-link arm: pins about z at the base and at the elbow, links of length
// l1 and l2 along x; tip frame "tip". Joints "theta1", "theta2", unbounded.
Skeleton PlanarTwoLink(double l1 = 1.0, double l2 = 1.0);

// The lecture's planar 3-link arm ("Bras 2D – 3 articulations"): joints theta1..theta3, tip "tip".
Skeleton PlanarThreeLink(double l1 = 1.0, double l2 = 0.8, double l3 = 0.5);

// Universal Robots UR5 from its published Denavit-Hartenberg parameters (standard DH, Universal
// Robots support article "DH parameters for calculations of kinematics and dynamics"):
//   d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823,
//   alpha1 = pi/2, alpha4 = pi/2, alpha5 = -pi/2. Joint limits +-2 pi. Tip frame "tool0".
Skeleton Ur5Dh();

// KUKA LBR iiwa 14 R820 as a standard-DH chain (d1 = 0.36, d3 = 0.42, d5 = 0.40, d7 = 0.126,
// alternating alpha = -pi/2, pi/2; from KUKA's data sheet link lengths 360/420/400/126 mm as used
// in the literature, e.g. Faria et al. 2018), limits from the data sheet (170, 120, 170, 120,
// 170, 120, 175 degrees). Tip frame "flange".
Skeleton Iiwa14Dh();

// Unimation PUMA 560 as a standard-DH chain (a2 = 0.4318, a3 = 0.0203, d3 = 0.15005,
// d4 = 0.4318, alpha = pi/2, 0, -pi/2, pi/2, -pi/2, 0; the classic parameters of Corke's Robotics
// Toolbox model, after Armstrong, Khatib and Burdick 1986), limits in degrees (-160, 160),
// (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266). A spherical wrist (axes 4, 5, 6
// meet) with parallel shoulder and elbow axes: 8 closed-form solutions. Tip frame "flange".
Skeleton Puma560Dh();

}  // namespace kin::samples

#endif  // KINEMATICS_SAMPLES_H_
