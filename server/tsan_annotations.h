// SPDX-License-Identifier: Apache-2.0
// File: server/tsan_annotations.h
//
// HandOff / TakeOver: the happens-before that gRPC guarantees between starting an operation
// (StartRead, StartWrite, Finish) on one thread and its reaction (OnReadDone, OnWriteDone,
// OnDone) on another, told to ThreadSanitizer, which cannot see it inside Debian's
// uninstrumented libgrpc. No-ops in other builds. Used by the reactors (service.cc,
// session_reactor.cc): HandOff(this) right before starting an operation, TakeOver(this) first
// thing in its reaction.

#ifndef KINEMATICS_SERVER_TSAN_ANNOTATIONS_H_
#define KINEMATICS_SERVER_TSAN_ANNOTATIONS_H_

#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace kin::server {

#if defined(__SANITIZE_THREAD__)
// HandOff: releases what this thread wrote to `reactor` to the thread of its next reaction.
inline void HandOff(void* reactor) { __tsan_release(reactor); }
// TakeOver: acquires what the thread that started the operation wrote to `reactor`.
inline void TakeOver(void* reactor) { __tsan_acquire(reactor); }
#else
inline void HandOff(void*) {}
inline void TakeOver(void*) {}
#endif

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_TSAN_ANNOTATIONS_H_
