// SPDX-License-Identifier: Apache-2.0
// File: clients/node/index.js
//
// The Node.js client of the kinematics.v1.Kinematics gRPC service. The .proto files are loaded
// at run time from the repository's proto/ folder (or KIN_PROTO_DIR / the protoDir option) with
// @grpc/proto-loader; calls go through @grpc/grpc-js. Every method returns a Promise.
//
// Like the C++ KinematicsClient, this client remembers the source of every skeleton it
// registered and, when a server answers NOT_FOUND "... is not registered" for such an id
// (evicted, restarted, or another replica behind a load balancer), retries the call once with
// the skeleton inline (cached by the server under the same id) and sends it inline on the next
// calls for that id too, so that every replica behind a round_robin balancer gets it. Every call
// carries a deadline (deadlineMs, default 10 s).
//
//   const { KinematicsClient } = require('kinematics-client');
//   const client = new KinematicsClient('127.0.0.1:50051');
//   const { info } = await client.registerUrdf(fs.readFileSync('panda.urdf', 'utf8'));
//   const fk = await client.forwardKinematics({ skeleton_id: info.skeleton_id,
//                                               configurations: [0, 0, 0, 0, 0, 0, 0, 0],
//                                               frames: ['panda_link8'] });
//
// Messages are plain objects with the proto's snake_case field names; enums are strings
// ('JOINT_TYPE_REVOLUTE'); 64-bit integers are strings; unset fields take their defaults.

'use strict';

const path = require('node:path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');

const DEFAULT_PROTO_DIR = path.resolve(__dirname, '..', '..', 'proto');
// Calls for an id that carry its skeleton inline after a NOT_FOUND (see _withSkeleton).
const INLINE_WINDOW = 16;

// loadProtos
//
// Loads kinematics/v1/kinematics.proto and grpc/health/v1/health.proto from `protoDir` and
// returns { v1, health }: the kinematics.v1 and grpc.health.v1 packages (service constructors).
function loadProtos(protoDir = process.env.KIN_PROTO_DIR || DEFAULT_PROTO_DIR) {
  const definition = protoLoader.loadSync(
    ['kinematics/v1/kinematics.proto', 'grpc/health/v1/health.proto'],
    {
      includeDirs: [protoDir],
      keepCase: true, // snake_case field names, as in the proto and the CLI's JSON
      longs: String,
      enums: String,
      defaults: true,
      oneofs: true, // sets a virtual field naming the member of each oneof that is set
    });
  const loaded = grpc.loadPackageDefinition(definition);
  return { v1: loaded.kinematics.v1, health: loaded.grpc.health.v1 };
}

// roundRobinServiceConfig
//
// A gRPC service config (JSON text) selecting the round_robin load-balancing policy, with a
// retry policy on UNAVAILABLE and CANCELLED (a replica that dies or drains; see docs/deploy.md)
// for every kinematics.v1.Kinematics method (all idempotent). Pass it as
// channelOptions['grpc.service_config'] with a target that resolves to several addresses
// (e.g. 'dns:///kinematics-headless.default.svc.cluster.local:50051').
function roundRobinServiceConfig() {
  return JSON.stringify({
    loadBalancingConfig: [{ round_robin: {} }],
    methodConfig: [{
      name: [{ service: 'kinematics.v1.Kinematics' }],
      retryPolicy: {
        maxAttempts: 4,
        initialBackoff: '0.05s',
        maxBackoff: '1s',
        backoffMultiplier: 2,
        retryableStatusCodes: ['UNAVAILABLE', 'CANCELLED'],
      },
    }],
  });
}

// True when an error is the server's NOT_FOUND for an unknown / evicted skeleton id.
function isUnknownSkeleton(err) {
  return err && err.code === grpc.status.NOT_FOUND &&
    typeof err.details === 'string' && err.details.includes('is not registered');
}

// KinematicsClient
class KinematicsClient {
  // target: 'host:port' or any gRPC target URI.
  // options: { deadlineMs = 10000, credentials (default insecure), protoDir, channelOptions,
  //            reregister = true }
  constructor(target, options = {}) {
    this.deadlineMs = options.deadlineMs ?? 10000;
    this.reregister = options.reregister ?? true;
    this.reregistrations = 0;
    const { v1, health } = loadProtos(options.protoDir);
    const credentials = options.credentials ?? grpc.credentials.createInsecure();
    const channelOptions = {
      'grpc.max_receive_message_length': 64 << 20,
      'grpc.max_send_message_length': 64 << 20,
      'grpc.keepalive_time_ms': 30000,
      'grpc.keepalive_timeout_ms': 10000,
      ...(options.channelOptions || {}),
    };
    this.stub = new v1.Kinematics(target, credentials, channelOptions);
    // The health stub shares the channel of the main stub.
    this.healthStub = new health.Health(target, credentials,
      { ...channelOptions, channelOverride: this.stub.getChannel() });
    this.sources = new Map(); // skeleton id -> SkeletonSource that registered it
    this.inlineCallsLeft = new Map(); // skeleton id -> calls still sent with it inline
  }

  close() {
    this.stub.close();
  }

  _deadline(callOptions) {
    const ms = callOptions?.deadlineMs ?? this.deadlineMs;
    return ms > 0 && Number.isFinite(ms) ? Date.now() + ms : Infinity;
  }

  _unary(stub, method, request, callOptions) {
    return new Promise((resolve, reject) => {
      stub[method](request, { deadline: this._deadline(callOptions) }, (err, response) => {
        if (err) reject(err); else resolve(response);
      });
    });
  }

  // register: a SkeletonSource ({ skeleton }, { urdf }, { bvh, bvh_scale }).
  // Resolves to a RegisterSkeletonResponse { info, already_registered }.
  async register(source, callOptions) {
    const response = await this._unary(this.stub, 'RegisterSkeleton', { source }, callOptions);
    this.sources.set(response.info.skeleton_id, source);
    return response;
  }

  registerUrdf(urdfText, callOptions) {
    return this.register({ urdf: urdfText }, callOptions);
  }

  registerSkeleton(skeleton, callOptions) {
    return this.register({ skeleton }, callOptions);
  }

  async _reregister(skeletonId) {
    const source = this.sources.get(skeletonId);
    if (source === undefined) return false;
    const response = await this.register(source);
    if (response.info.skeleton_id !== skeletonId) {
      throw new Error(`re-registration of '${skeletonId}' returned another id ` +
        `'${response.info.skeleton_id}' (server version mismatch?)`);
    }
    this.reregistrations += 1;
    return true;
  }

  // The request with its remembered skeleton inline, or null. afterMiss: a NOT_FOUND was just
  // seen for the id; opens a window of INLINE_WINDOW calls that carry the skeleton inline.
  _withInline(request, afterMiss) {
    const id = request.skeleton_id;
    if (!this.reregister || !id || !this.sources.has(id)) return null;
    if (afterMiss) {
      this.inlineCallsLeft.set(id, INLINE_WINDOW);
    } else {
      const left = this.inlineCallsLeft.get(id);
      if (left === undefined) return null;
      if (left <= 1) this.inlineCallsLeft.delete(id); else this.inlineCallsLeft.set(id, left - 1);
    }
    const copy = { ...request, inline_skeleton: this.sources.get(id) };
    delete copy.skeleton_id;
    return copy;
  }

  // A call on a request that names a skeleton id. On NOT_FOUND for an id this client
  // registered, the call is retried once with the skeleton sent inline, and so are the next
  // INLINE_WINDOW calls for that id: behind a load balancer, re-registering through the channel
  // would reach another replica than the one that missed, while an inline skeleton is cached by
  // whichever replica serves the call, under the same id.
  async _withSkeleton(method, request, callOptions) {
    const checkId = (response) => {
      // Interpolate and ComputeCartesianPath answers carry no skeleton_id.
      if (response.skeleton_id !== undefined && response.skeleton_id !== request.skeleton_id) {
        throw new Error(`skeleton_id '${request.skeleton_id}' sent inline was cached as ` +
          `'${response.skeleton_id}' (server version mismatch?)`);
      }
      return response;
    };
    const windowed = this._withInline(request, false);
    try {
      const response = await this._unary(this.stub, method, windowed ?? request, callOptions);
      return windowed ? checkId(response) : response;
    } catch (err) {
      if (!isUnknownSkeleton(err)) throw err;
      const retry = this._withInline(request, true);
      if (!retry) throw err;
      const response = checkId(await this._unary(this.stub, method, retry, callOptions));
      this.reregistrations += 1;
      return response;
    }
  }

  // GetSkeleton cannot carry its skeleton: re-register, then retry once.
  async getSkeleton(skeletonId, callOptions) {
    const request = { skeleton_id: skeletonId };
    try {
      return await this._unary(this.stub, 'GetSkeleton', request, callOptions);
    } catch (err) {
      if (this.reregister && isUnknownSkeleton(err) && await this._reregister(skeletonId)) {
        return this._unary(this.stub, 'GetSkeleton', request, callOptions);
      }
      throw err;
    }
  }

  // forwardKinematics: a ForwardKinematicsRequest { skeleton_id | inline_skeleton,
  // configurations (row-major [N][nq]), frames, reference_frame, layout }.
  forwardKinematics(request, callOptions) {
    return this._withSkeleton('ForwardKinematics', request, callOptions);
  }

  // computeJacobian: { skeleton_id, configuration, frame, point, expressed_in }.
  computeJacobian(request, callOptions) {
    return this._withSkeleton('ComputeJacobian', request, callOptions);
  }

  // solveIk: { skeleton_id, options, problems: [{ seed, targets }] }.
  solveIk(request, callOptions) {
    return this._withSkeleton('SolveIk', request, callOptions);
  }

  // describeChain: { skeleton_id, base, tip, configuration, locked_joints } -> the closed form
  // IK_METHOD_ANALYTIC would use (geometry, reversed, joints, max_solutions) or its reason.
  describeChain(request, callOptions) {
    return this._withSkeleton('DescribeChain', request, callOptions);
  }

  // interpolate: { skeleton_id, keyframes: [{ time, configuration }], sample_times | rate_hz,
  // scalar, rotation, clamp_to_limits }.
  interpolate(request, callOptions) {
    return this._withSkeleton('Interpolate', request, callOptions);
  }

  // computeCartesianPath: { skeleton_id, frame, point, start, waypoints: [{ position,
  // orientation }], max_step_m, max_step_rad, jump_threshold, ik_options }.
  computeCartesianPath(request, callOptions) {
    return this._withSkeleton('ComputeCartesianPath', request, callOptions);
  }

  // playMotion: { bvh (text) | skeleton_id + motion, frames, first_frame, frame_count, stride,
  // bvh_scale, layout }.
  playMotion(request, callOptions) {
    return this._withSkeleton('PlayMotion', request, callOptions);
  }

  // health: the grpc.health.v1 status string ('SERVING', 'NOT_SERVING', ...) of `service`.
  async health(service = '', callOptions) {
    const response = await this._unary(this.healthStub, 'Check', { service }, callOptions);
    return response.status;
  }

  // openIkSession: opens an IkSession with an IkSessionOpen { skeleton_id | inline_skeleton,
  // options, seed } and resolves once the server answered with the session's SkeletonInfo.
  // Re-registers a remembered skeleton on NOT_FOUND. options.deadlineMs bounds the whole
  // session (default: none).
  async openIkSession(open, options = {}) {
    try {
      return await this._openIkSession(open, options);
    } catch (err) {
      const retry = isUnknownSkeleton(err) ? this._withInline(open, true) : null;
      if (retry) {
        const session = await this._openIkSession(retry, options);
        this.reregistrations += 1;
        return session;
      }
      throw err;
    }
  }

  async _openIkSession(open, options) {
    const deadline = options.deadlineMs > 0 ? Date.now() + options.deadlineMs : Infinity;
    const session = new IkSession(this.stub.IkSession({ deadline }));
    const first = await session._send({ open });
    session.info = first.opened;
    return session;
  }
}

// IkSession
//
// One open IkSession stream: solve() sends an IkSessionTargets and resolves to the IkResult,
// warm-started by the server from the previous solution. One request in flight at a time is
// the intended use, but requests may be pipelined: responses come back in order.
class IkSession {
  constructor(call) {
    this.call = call;
    this.pending = []; // { resolve, reject } in request order
    this.error = null;
    this.sequence = 0;
    this.info = null;
    this.finished = new Promise((resolve) => {
      call.on('status', (status) => resolve(status));
    });
    call.on('data', (response) => {
      const waiter = this.pending.shift();
      if (waiter) waiter.resolve(response);
    });
    call.on('error', (err) => {
      this.error = err;
      for (const waiter of this.pending.splice(0)) waiter.reject(err);
    });
    call.on('end', () => {
      const err = this.error ?? new Error('IkSession: the server ended the stream');
      for (const waiter of this.pending.splice(0)) waiter.reject(err);
    });
  }

  _send(request) {
    if (this.error) return Promise.reject(this.error);
    return new Promise((resolve, reject) => {
      this.pending.push({ resolve, reject });
      this.call.write(request);
    });
  }

  // solve: an IkSessionTargets { targets, sequence, reseed } or an array of IkTarget.
  // Resolves to { result, sequence } (the IkSessionResponse).
  solve(targets) {
    const message = Array.isArray(targets) ? { targets } : { ...targets };
    if (!message.sequence) message.sequence = String(++this.sequence);
    return this._send({ targets: message });
  }

  // close: half-closes the stream and resolves to the final gRPC status { code, details }.
  async close() {
    this.call.end();
    return this.finished;
  }
}

module.exports = {
  KinematicsClient,
  IkSession,
  loadProtos,
  roundRobinServiceConfig,
  grpc,
};
