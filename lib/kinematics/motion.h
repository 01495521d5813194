// File: kinematics/motion.h
//
// A motion clip: one configuration per frame, sampled at a fixed frame time.

#ifndef KINEMATICS_MOTION_H_
#define KINEMATICS_MOTION_H_

#include <Eigen/Core>

namespace kin {

// Motion
//
// A clip on a Model: column k of `frames` is the configuration (size nq) at time k * frame_time.
struct Motion {
  double frame_time = 0.0;  // seconds between frames, finite and > 0
  Eigen::MatrixXd frames;   // nq x frame_count configurations
  int frame_count() const { return static_cast<int>(frames.cols()); }
};

}  // namespace kin

#endif  // KINEMATICS_MOTION_H_
