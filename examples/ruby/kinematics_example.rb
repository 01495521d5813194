# SPDX-License-Identifier: Apache-2.0
# kinematics_example.rb: a Ruby client of kinematics.v1.Kinematics that checks its answers.
#
# Health check, RegisterSkeleton (an inline planar 2-link URDF, links 1.0 m and 0.7 m),
# ForwardKinematics against the closed form, ComputeJacobian against the closed form, SolveIk
# (FK of the answer reaches the target), one IkSession round trip, and the NOT_FOUND and
# INVALID_ARGUMENT paths with their exact gRPC codes. Exits 1 when any check fails.
#
#   ruby -I GEN_DIR kinematics_example.rb [--server=127.0.0.1:50051]   (default $KIN_SERVER)
#
# GEN_DIR holds the code grpc_tools_ruby_protoc generated from proto/ (see run.sh).

require 'grpc'
require 'grpc/health/v1/health_services_pb' # shipped by ruby-grpc (Grpc::Health::V1)
require 'kinematics/v1/kinematics_services_pb' # generated: ::Kinematics::V1

# The generated service module is ::Kinematics::V1::Kinematics (Stub, Service): inside
# `module Kinematics::V1` a bare `Kinematics` would mean that module, so spell the full path.
KV1 = ::Kinematics::V1
Health = ::Grpc::Health::V1
Codes = ::GRPC::Core::StatusCodes

L1 = 1.0 # link lengths of the URDF below (metres)
L2 = 0.7

URDF = <<~XML
  <?xml version="1.0"?>
  <robot name="ruby_example_2link">
    <link name="base"/><link name="link1"/><link name="link2"/><link name="tip"/>
    <joint name="q1" type="continuous">
      <parent link="base"/><child link="link1"/>
      <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    </joint>
    <joint name="q2" type="continuous">
      <parent link="link1"/><child link="link2"/>
      <origin xyz="1.0 0 0"/><axis xyz="0 0 1"/>
    </joint>
    <joint name="tip" type="fixed">
      <parent link="link2"/><child link="tip"/>
      <origin xyz="0.7 0 0"/>
    </joint>
  </robot>
XML

$failures = 0

def check(ok, msg)
  puts "#{ok ? 'ok   ' : 'FAIL '} #{msg}"
  $failures += 1 unless ok
end

# Closed-form position of the tip.
def tip_xy(q1, q2)
  [L1 * Math.cos(q1) + L2 * Math.cos(q1 + q2), L1 * Math.sin(q1) + L2 * Math.sin(q1 + q2)]
end

def deadline(seconds = 5)
  Time.now + seconds
end

# The tip's pose (x y z qw qx qy qz) at q.
def fk_tip(stub, id, q)
  r = stub.forward_kinematics(
    KV1::ForwardKinematicsRequest.new(skeleton_id: id, configurations: q, frames: ['tip']),
    deadline: deadline
  )
  raise "fk: pose_size #{r.pose_size}, #{r.poses.size} values" unless r.pose_size == 7 && r.poses.size == 7

  r.poses.to_a
end

# The block raises GRPC::BadStatus with `code` and a message (`details`) containing `contains`.
def expect_code(what, code, contains)
  yield
  check(false, "#{what}: the call succeeded (want code #{code})")
rescue GRPC::BadStatus => e
  check(e.code == code && e.details.include?(contains),
        "#{what}: code #{e.code} (want #{code}, message containing #{contains.inspect}): #{e.details.inspect}")
end

def run(addr)
  creds = :this_channel_is_insecure
  stub = KV1::Kinematics::Stub.new(addr, creds)
  health = Health::Health::Stub.new(addr, creds)

  # Health.
  h = health.check(Health::HealthCheckRequest.new(service: 'kinematics.v1.Kinematics'), deadline: deadline(10))
  check(h.status == :SERVING, "health: #{h.status}")

  # RegisterSkeleton.
  info = stub.register_skeleton(
    KV1::RegisterSkeletonRequest.new(source: KV1::SkeletonSource.new(urdf: URDF)), deadline: deadline
  ).info
  id = info.skeleton_id
  check(id.size == 64 && info.nq == 2 && info.nv == 2,
        "register: id #{id}, nq #{info.nq}, nv #{info.nv}, joints #{info.joint_names.to_a}")

  # ForwardKinematics against the closed form (a rotation about z by q1 + q2).
  q1 = 0.5
  q2 = 0.8
  p = fk_tip(stub, id, [q1, q2])
  x, y = tip_xy(q1, q2)
  half = (q1 + q2) / 2
  err_pos = Math.hypot(p[0] - x, p[1] - y) + p[2].abs
  err_rot = (p[3] - Math.cos(half)).abs + p[4].abs + p[5].abs + (p[6] - Math.sin(half)).abs
  check(err_pos < 1e-9 && err_rot < 1e-9,
        format('fk: tip (%.6f, %.6f, %.6f), closed form (%.6f, %.6f, 0)', p[0], p[1], p[2], x, y))

  # ComputeJacobian against the closed form, both columns:
  # d(x, y)/dq1 = (-y, x), d(x, y)/dq2 = (-l2 sin(q1+q2), l2 cos(q1+q2)), angular z 1.
  r = stub.compute_jacobian(
    KV1::ComputeJacobianRequest.new(skeleton_id: id, configuration: [q1, q2], frame: 'tip'), deadline: deadline
  )
  jac = r.jacobian.to_a
  check(r.rows == 6 && r.cols == 2 && jac.size == 12, "jacobian: #{r.rows} x #{r.cols}")
  if jac.size == 12
    want = [[-y, x, 0, 0, 0, 1], [-L2 * Math.sin(q1 + q2), L2 * Math.cos(q1 + q2), 0, 0, 0, 1]]
    2.times do |j|
      col = (0...6).map { |i| jac[i * r.cols + j] }
      worst = col.each_with_index.map { |v, i| (v - want[j][i]).abs }.max
      check(worst < 1e-9, "jacobian column #{j}: #{col.map { |v| v.round(6) }}, worst difference #{worst}")
    end
  end

  # SolveIk: a reachable target (the tip at q = (0.3, 1.1)), from another seed.
  tx, ty = tip_xy(0.3, 1.1)
  target = KV1::IkTarget.new(frame: 'tip', position: KV1::Vector3.new(x: tx, y: ty))
  r = stub.solve_ik(
    KV1::SolveIkRequest.new(
      skeleton_id: id,
      options: KV1::IkOptions.new(method: :IK_METHOD_DAMPED_LEAST_SQUARES, timeout_ms: 200),
      problems: [KV1::IkProblem.new(seed: [0.1, 0.2], targets: [target])]
    ),
    deadline: deadline
  )
  raise "solve_ik: #{r.results.size} results" unless r.results.size == 1

  res = r.results[0]
  q = res.configuration.to_a
  # IkResult.method: `res.method` is Kernel#method (ArgumentError); read the field by name.
  check(res.converged && q.size == 2, "solve_ik: converged #{res.converged}, method #{res['method']}, q #{q}")
  check(res['method'] == :IK_METHOD_DAMPED_LEAST_SQUARES, "solve_ik: res['method'] is #{res['method']}")
  begin
    res.method
    puts "note  res.method no longer raises: the README's pitfall is gone with this protobuf gem"
  rescue ArgumentError => e
    puts "note  res.method raises ArgumentError (#{e.message}): Kernel#method, hence res['method']"
  end
  if q.size == 2
    p = fk_tip(stub, id, q)
    d = Math.hypot(p[0] - tx, p[1] - ty)
    check(d < 1e-4, format('solve_ik: FK of the answer is %.3g m from the target', d))
  end

  # IkSession: open and read `opened`, send one target and read its answer, then end the
  # request stream (the client half-closes) and read to the end of the stream (OK).
  requests = Queue.new
  outgoing = Enumerator.new do |y|
    while (m = requests.pop) != :close
      y << m
    end
  end
  requests << KV1::IkSessionRequest.new(open: KV1::IkSessionOpen.new(skeleton_id: id, seed: [0.2, 1.0]))
  answers = []
  stub.ik_session(outgoing, deadline: deadline(10)).each do |a|
    answers << a
    if a.opened # the answer to `open`: send the one target
      requests << KV1::IkSessionRequest.new(targets: KV1::IkSessionTargets.new(targets: [target], sequence: 7))
    else # the answer to the target: close our side
      requests << :close
    end
  end
  check(answers.size == 2 && answers[0].opened&.skeleton_id == id && answers[0].result.nil?,
        "ik_session: #{answers.size} answers, opened on #{answers[0]&.opened&.skeleton_id}")
  res = answers[1]&.result
  q = res ? res.configuration.to_a : []
  check(answers[1]&.sequence == 7 && res&.converged && q.size == 2,
        "ik_session: sequence #{answers[1]&.sequence}, converged #{res&.converged}, q #{q}")
  if q.size == 2
    sx, sy = tip_xy(q[0], q[1])
    d = Math.hypot(sx - tx, sy - ty)
    check(d < 1e-4, format('ik_session: closed-form FK of the answer is %.3g m from the target', d))
  end
  check(true, 'ik_session: stream ended with OK') # a non-OK end raises GRPC::BadStatus above

  # NOT_FOUND: an id nobody registered.
  expect_code('unknown skeleton id', Codes::NOT_FOUND, 'is not registered') { fk_tip(stub, '0' * 64, [0, 0]) }

  # INVALID_ARGUMENT: 3 configuration values for nq = 2.
  expect_code('wrong configuration size', Codes::INVALID_ARGUMENT, 'configurations') { fk_tip(stub, id, [0, 0, 0]) }
end

addr = ARGV.map { |a| a[/\A--server=(.*)\z/, 1] }.compact.first || ENV['KIN_SERVER'] || '127.0.0.1:50051'
begin
  run(addr)
rescue StandardError => e # GRPC::BadStatus of an unexpected failure, or a raise above
  check(false, "#{e.class}: #{e.message}")
end
if $failures.positive?
  puts "#{$failures} check(s) failed"
  exit 1
end
puts 'all checks passed'
