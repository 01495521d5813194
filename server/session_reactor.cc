// SPDX-License-Identifier: Apache-2.0
// File: server/session_reactor.cc
//
// The IkSession stream of KinematicsService: SessionReactor reads a message, runs one
// KinematicsCore::Session step on the CPU pool (ik_handlers.cc) and writes its answer.

#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/service.h"
#include "server/status_mapping.h"
#include "server/tsan_annotations.h"

namespace kin::server {

// SessionReactor: one IkSession stream. At most one read or one write is outstanding at any
// time (read -> solve on the pool -> write -> read ...), which is gRPC's flow control: a client
// that stops reading stops the session.
class KinematicsService::SessionReactor final : public grpc::ServerBidiReactor<Raw, Raw> {
 public:
  SessionReactor(KinematicsService* service, grpc::CallbackServerContext* ctx)
      : service_(service), ctx_(ctx), session_(&service->core_) {
    ++service_->in_flight_;
    if (service_->draining_.load()) {
      Finish(ToGrpcStatus(ShuttingDown()));
      return;
    }
    // Only admitted sessions count, so refused ones never inflate the number in the message.
    const int max_sessions = service_->core_.options().max_sessions;
    int open = service_->sessions_.load();
    do {
      if (open >= max_sessions) {
        const absl::Status status = absl::ResourceExhaustedError(absl::StrCat(
            "IkSession: ", open, " sessions are open, the server's limit --max_sessions = ",
            max_sessions, "; close one or retry later"));
        service_->LogFailure("IkSession", status);
        Finish(ToGrpcStatus(status));
        return;
      }
    } while (!service_->sessions_.compare_exchange_weak(open, open + 1));
    admitted_ = true;
    HandOff(this);
    StartRead(&raw_request_);
  }

  void OnReadDone(bool ok) override {
    TakeOver(this);
    if (!ok) {  // the client closed its side (or the call ended)
      Finish(ToGrpcStatus(absl::OkStatus()));
      return;
    }
    ++messages_;
    const absl::Status parsed = ParseRaw(
        raw_request_, absl::StrCat("IkSession: message ", messages_, " of the stream"), &request_);
    if (!parsed.ok()) {
      service_->LogFailure("IkSession", parsed);
      Finish(ToGrpcStatus(parsed));
      return;
    }
    const absl::Time queued_at = absl::Now();
    if (!service_->Run(service_->Pooled(/*heavy=*/true), [this, queued_at] {
          service_->core_.ObserveSchedulingDelay(absl::Now() - queued_at);
          Step();
        })) {
      const absl::Status status = Overloaded("IkSession");
      service_->LogFailure("IkSession", status);
      Finish(ToGrpcStatus(status));
    }
  }

  void OnWriteDone(bool ok) override {
    TakeOver(this);
    if (!ok) {
      Finish(ToGrpcStatus(absl::CancelledError("IkSession: write failed")));
      return;
    }
    HandOff(this);
    StartRead(&raw_request_);
  }

  void OnDone() override {
    TakeOver(this);
    if (admitted_) --service_->sessions_;
    --service_->in_flight_;
    delete this;
  }

 private:
  void Step() {
    response_.Clear();
    const CallContext cc = MakeCallContext(ctx_);
    absl::Status status = cc.Check("IkSession");
    if (status.ok()) status = session_.Handle(request_, &response_, cc);
    if (status.ok()) status = SerializeRaw(response_, &raw_response_);
    if (cc.ik_stop != absl::InfinitePast()) {
      service_->core_.ObserveIkOvershoot(absl::Now() - cc.ik_stop);
    }
    HandOff(this);
    if (!status.ok()) {
      service_->LogFailure("IkSession", status);
      Finish(ToGrpcStatus(status));
      return;
    }
    StartWrite(&raw_response_);
  }

  KinematicsService* service_;
  grpc::CallbackServerContext* ctx_;
  KinematicsCore::Session session_;
  int64_t messages_ = 0;
  bool admitted_ = false;  // counted in sessions_
  Raw raw_request_;
  Raw raw_response_;
  v1::IkSessionRequest request_;
  v1::IkSessionResponse response_;
};

grpc::ServerBidiReactor<KinematicsService::Raw, KinematicsService::Raw>*
KinematicsService::IkSession(grpc::CallbackServerContext* ctx) {
  return new SessionReactor(this, ctx);
}

}  // namespace kin::server
