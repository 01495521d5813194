// SPDX-License-Identifier: Apache-2.0
// KinematicsExample: a Java client of the kinematics service, checked against closed forms.
//
// Usage: java -cp ... KinematicsExample HOST:PORT URDF_FILE
//   (examples/java/run.sh builds the classpath, starts the server and runs this.)
//
// Calls, each checked: grpc.health.v1.Health/Check, RegisterSkeleton (the planar 2-link URDF,
// l1 = l2 = 1 m, both joints about z), ForwardKinematics (tip against the closed form),
// ComputeJacobian (every column against central finite differences of FK and the closed form),
// SolveIk (FK of the answer reaches the target), one IkSession round trip (open, one target,
// the answer, half-close, the server completes), NOT_FOUND for an unknown skeleton id (message
// contains "is not registered") and INVALID_ARGUMENT for a configuration of the wrong size.
// Prints one line per check and a closing "N passed, N failed" line; exit status 1 when any
// check failed (2 for a usage error).

import io.grpc.ManagedChannel;
import io.grpc.ManagedChannelBuilder;
import io.grpc.Status;
import io.grpc.StatusRuntimeException;
import io.grpc.health.v1.HealthCheckRequest;
import io.grpc.health.v1.HealthCheckResponse;
import io.grpc.health.v1.HealthGrpc;
import io.grpc.stub.StreamObserver;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.List;
import java.util.concurrent.LinkedBlockingQueue;
import java.util.concurrent.TimeUnit;
import kinematics.v1.ComputeJacobianRequest;
import kinematics.v1.ComputeJacobianResponse;
import kinematics.v1.ForwardKinematicsRequest;
import kinematics.v1.ForwardKinematicsResponse;
import kinematics.v1.IkOptions;
import kinematics.v1.IkProblem;
import kinematics.v1.IkResult;
import kinematics.v1.IkSessionOpen;
import kinematics.v1.IkSessionRequest;
import kinematics.v1.IkSessionResponse;
import kinematics.v1.IkSessionTargets;
import kinematics.v1.IkTarget;
import kinematics.v1.KinematicsGrpc;
import kinematics.v1.RegisterSkeletonRequest;
import kinematics.v1.RegisterSkeletonResponse;
import kinematics.v1.SkeletonInfo;
import kinematics.v1.SkeletonSource;
import kinematics.v1.SolveIkRequest;
import kinematics.v1.SolveIkResponse;
import kinematics.v1.Vector3;

public final class KinematicsExample {
  private static final long DEADLINE_MS = 10_000;  // per call
  private static final double L1 = 1.0;
  private static final double L2 = 1.0;

  private static int passed = 0;
  private static int failed = 0;

  private static void check(String name, boolean ok, String detail) {
    if (ok) {
      passed++;
      System.out.println("ok   " + name + (detail.isEmpty() ? "" : ": " + detail));
    } else {
      failed++;
      System.out.println("FAIL " + name + (detail.isEmpty() ? "" : ": " + detail));
    }
  }

  // Closed-form FK of the planar 2-link arm's tip (x, y).
  private static double[] tip(double t1, double t2) {
    return new double[] {L1 * Math.cos(t1) + L2 * Math.cos(t1 + t2),
                         L1 * Math.sin(t1) + L2 * Math.sin(t1 + t2)};
  }

  // Tip position (x, y, z) from the server's FK of one configuration, POSITION_QUATERNION layout.
  private static double[] serverTip(KinematicsGrpc.KinematicsBlockingStub stub, String id,
                                    double t1, double t2) {
    ForwardKinematicsResponse r = stub.withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .forwardKinematics(ForwardKinematicsRequest.newBuilder()
            .setSkeletonId(id).addConfigurations(t1).addConfigurations(t2).addFrames("tip")
            .build());
    if (r.getPoseSize() != 7 || r.getPosesCount() != 7) {
      throw new IllegalStateException("FK answer: pose_size " + r.getPoseSize() + ", "
          + r.getPosesCount() + " values (want 7, 7)");
    }
    return new double[] {r.getPoses(0), r.getPoses(1), r.getPoses(2)};
  }

  // The gRPC code of a failed call, or null when the call succeeded.
  private interface Call {
    void run();
  }

  private static StatusRuntimeException failure(Call call) {
    try {
      call.run();
      return null;
    } catch (StatusRuntimeException e) {
      return e;
    }
  }

  public static void main(String[] args) throws Exception {
    if (args.length != 2) {
      System.err.println("usage: KinematicsExample HOST:PORT URDF_FILE");
      System.exit(2);
    }
    String target = args[0];
    String urdf = new String(Files.readAllBytes(Paths.get(args[1])), StandardCharsets.UTF_8);

    ManagedChannel channel = ManagedChannelBuilder.forTarget(target).usePlaintext().build();
    try {
      run(channel, urdf);
    } catch (StatusRuntimeException e) {
      check("unexpected RPC error", false, fmt(e.getStatus()));
    } finally {
      channel.shutdownNow();
      channel.awaitTermination(5, TimeUnit.SECONDS);
    }
    System.out.println(passed + " passed, " + failed + " failed");
    System.exit(failed == 0 && passed > 0 ? 0 : 1);
  }

  private static void run(ManagedChannel channel, String urdf) throws Exception {
    // --- Health.
    HealthGrpc.HealthBlockingStub health = HealthGrpc.newBlockingStub(channel);
    HealthCheckResponse h = health.withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .check(HealthCheckRequest.newBuilder().setService("kinematics.v1.Kinematics").build());
    check("health", h.getStatus() == HealthCheckResponse.ServingStatus.SERVING,
          h.getStatus().toString());

    // --- RegisterSkeleton from URDF text.
    KinematicsGrpc.KinematicsBlockingStub stub = KinematicsGrpc.newBlockingStub(channel);
    RegisterSkeletonResponse reg = stub.withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .registerSkeleton(RegisterSkeletonRequest.newBuilder()
            .setSource(SkeletonSource.newBuilder().setUrdf(urdf)).build());
    SkeletonInfo info = reg.getInfo();
    String id = info.getSkeletonId();
    check("register", id.matches("[0-9a-f]{64}") && info.getNq() == 2 && info.getNv() == 2
              && info.getJointNamesList().equals(List.of("theta1", "theta2"))
              && info.getFrameNamesList().contains("tip"),
          "id " + id + ", nq " + info.getNq() + ", nv " + info.getNv() + ", joints "
              + info.getJointNamesList() + ", already_registered " + reg.getAlreadyRegistered());

    // --- ForwardKinematics against the closed form.
    final double t1 = 0.5;
    final double t2 = -0.3;
    double[] p = serverTip(stub, id, t1, t2);
    double[] want = tip(t1, t2);
    double fkErr = Math.max(Math.abs(p[0] - want[0]),
                            Math.max(Math.abs(p[1] - want[1]), Math.abs(p[2])));
    check("fk", fkErr < 1e-9, String.format("tip (%.6f, %.6f, %.6f), closed form (%.6f, %.6f, 0),"
                                            + " error %.1e", p[0], p[1], p[2], want[0], want[1],
                                            fkErr));

    // --- ComputeJacobian: each linear column against central differences of the server's FK
    // and against the closed form; angular rows are (0, 0, 1) for both pins.
    ComputeJacobianResponse jr = stub.withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .computeJacobian(ComputeJacobianRequest.newBuilder()
            .setSkeletonId(id).addConfiguration(t1).addConfiguration(t2).setFrame("tip").build());
    boolean shape = jr.getRows() == 6 && jr.getCols() == 2 && jr.getJacobianCount() == 12;
    check("jacobian shape", shape, jr.getRows() + " x " + jr.getCols());
    if (shape) {
      final double h2 = 1e-6;
      double fdErr = 0;
      double cfErr = 0;
      double angErr = 0;
      double[][] closed = {
          {-L1 * Math.sin(t1) - L2 * Math.sin(t1 + t2), L1 * Math.cos(t1) + L2 * Math.cos(t1 + t2)},
          {-L2 * Math.sin(t1 + t2), L2 * Math.cos(t1 + t2)}};
      for (int c = 0; c < 2; c++) {
        double[] plus = c == 0 ? serverTip(stub, id, t1 + h2, t2) : serverTip(stub, id, t1, t2 + h2);
        double[] minus = c == 0 ? serverTip(stub, id, t1 - h2, t2) : serverTip(stub, id, t1, t2 - h2);
        for (int r = 0; r < 3; r++) {
          double j = jr.getJacobian(r * 2 + c);
          double fd = (plus[r] - minus[r]) / (2 * h2);
          fdErr = Math.max(fdErr, Math.abs(j - fd));
          cfErr = Math.max(cfErr, Math.abs(j - (r < 2 ? closed[c][r] : 0.0)));
          double w = jr.getJacobian((r + 3) * 2 + c);
          angErr = Math.max(angErr, Math.abs(w - (r == 2 ? 1.0 : 0.0)));
        }
      }
      check("jacobian vs finite differences", fdErr < 1e-6, String.format("max error %.1e", fdErr));
      check("jacobian vs closed form", cfErr < 1e-9 && angErr < 1e-9,
            String.format("linear %.1e, angular %.1e", cfErr, angErr));
    }

    // --- SolveIk: a reachable tip position; FK of the answer must reach it.
    final double tx = 1.2;
    final double ty = 0.5;
    SolveIkResponse ik = stub.withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .solveIk(SolveIkRequest.newBuilder()
            .setSkeletonId(id)
            .setOptions(IkOptions.newBuilder().setPositionTolerance(1e-6).setTimeoutMs(1000))
            .addProblems(IkProblem.newBuilder().addSeed(0.3).addSeed(0.8)
                .addTargets(IkTarget.newBuilder().setFrame("tip")
                    .setPosition(Vector3.newBuilder().setX(tx).setY(ty))))
            .build());
    if (ik.getResultsCount() != 1 || ik.getResults(0).getConfigurationCount() != 2) {
      check("solve_ik", false, "answer has " + ik.getResultsCount() + " results");
    } else {
      IkResult res = ik.getResults(0);
      double[] q = {res.getConfiguration(0), res.getConfiguration(1)};
      double[] reached = serverTip(stub, id, q[0], q[1]);
      double err = Math.hypot(reached[0] - tx, reached[1] - ty);
      check("solve_ik", res.getConverged() && err < 1e-5,
            String.format("converged %b, %s, q (%.6f, %.6f), FK distance to target %.1e",
                          res.getConverged(), res.getStopReason(), q[0], q[1], err));
    }

    // --- IkSession: open, one target, read the answer, half-close, the server completes.
    sessionRoundTrip(channel, id);

    // --- NOT_FOUND: an unknown skeleton id.
    String unknown = "0".repeat(64);
    StatusRuntimeException nf = failure(() -> serverTip(stub, unknown, 0, 0));
    check("NOT_FOUND for an unknown id",
          nf != null && nf.getStatus().getCode() == Status.Code.NOT_FOUND
              && nf.getStatus().getDescription() != null
              && nf.getStatus().getDescription().contains("is not registered"),
          nf == null ? "call succeeded" : fmt(nf.getStatus()));

    // --- INVALID_ARGUMENT: 3 values for a skeleton with nq = 2.
    StatusRuntimeException ia = failure(() -> stub
        .withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS)
        .forwardKinematics(ForwardKinematicsRequest.newBuilder().setSkeletonId(id)
            .addConfigurations(0.1).addConfigurations(0.2).addConfigurations(0.3).build()));
    check("INVALID_ARGUMENT for a configuration of the wrong size",
          ia != null && ia.getStatus().getCode() == Status.Code.INVALID_ARGUMENT,
          ia == null ? "call succeeded" : fmt(ia.getStatus()));
  }

  // One IkSession: the async stub's bidi stream, answers collected into a queue.
  private static void sessionRoundTrip(ManagedChannel channel, String id) throws Exception {
    final Object done = new Object();  // marks onCompleted in the queue
    LinkedBlockingQueue<Object> events = new LinkedBlockingQueue<>();
    StreamObserver<IkSessionResponse> answers = new StreamObserver<IkSessionResponse>() {
      @Override public void onNext(IkSessionResponse r) { events.add(r); }
      @Override public void onError(Throwable t) { events.add(t); }
      @Override public void onCompleted() { events.add(done); }
    };
    StreamObserver<IkSessionRequest> requests = KinematicsGrpc.newStub(channel)
        .withDeadlineAfter(DEADLINE_MS, TimeUnit.MILLISECONDS).ikSession(answers);

    requests.onNext(IkSessionRequest.newBuilder()
        .setOpen(IkSessionOpen.newBuilder().setSkeletonId(id).addSeed(0.3).addSeed(0.8)).build());
    Object first = events.poll(DEADLINE_MS, TimeUnit.MILLISECONDS);
    boolean opened = first instanceof IkSessionResponse
        && ((IkSessionResponse) first).hasOpened()
        && ((IkSessionResponse) first).getOpened().getSkeletonId().equals(id);
    check("ik_session open", opened, describe(first));
    if (!opened) {
      requests.onError(Status.CANCELLED.withDescription("open failed").asRuntimeException());
      return;
    }

    final double tx = 1.21;
    final double ty = 0.52;
    requests.onNext(IkSessionRequest.newBuilder()
        .setTargets(IkSessionTargets.newBuilder().setSequence(7)
            .addTargets(IkTarget.newBuilder().setFrame("tip")
                .setPosition(Vector3.newBuilder().setX(tx).setY(ty))))
        .build());
    Object second = events.poll(DEADLINE_MS, TimeUnit.MILLISECONDS);
    boolean solved = false;
    String detail = describe(second);
    if (second instanceof IkSessionResponse && ((IkSessionResponse) second).hasResult()) {
      IkSessionResponse r = (IkSessionResponse) second;
      IkResult res = r.getResult();
      if (res.getConfigurationCount() == 2) {
        double[] reached = tip(res.getConfiguration(0), res.getConfiguration(1));
        double err = Math.hypot(reached[0] - tx, reached[1] - ty);
        solved = r.getSequence() == 7 && res.getConverged() && err < 1e-4;
        detail = String.format("sequence %d, converged %b, closed-form FK distance %.1e",
                               r.getSequence(), res.getConverged(), err);
      }
    }
    check("ik_session step", solved, detail);

    requests.onCompleted();  // half-close: the server then ends the stream with OK
    Object last = events.poll(DEADLINE_MS, TimeUnit.MILLISECONDS);
    check("ik_session completes", last == done,
          last == done ? "OK after half-close" : describe(last));
  }

  // "CODE: description", without the cause's stack trace that Status.toString() appends.
  private static String fmt(Status s) {
    return s.getCode() + (s.getDescription() == null ? "" : ": " + s.getDescription());
  }

  private static String describe(Object event) {
    if (event == null) return "no answer within " + DEADLINE_MS + " ms";
    if (event instanceof Throwable) return fmt(Status.fromThrowable((Throwable) event));
    if (event instanceof IkSessionResponse) {
      IkSessionResponse r = (IkSessionResponse) event;
      return r.hasOpened() ? "opened " + r.getOpened().getSkeletonId()
                           : r.hasResult() ? "result, sequence " + r.getSequence() : "empty answer";
    }
    return "stream completed";
  }
}
