<?php
// SPDX-License-Identifier: Apache-2.0
// examples/http/client.php — the JSON-over-HTTP interface from PHP (Debian 12: php-cli 8.2 and
// php-curl; Debian has no PHP gRPC extension, so HTTP/JSON is how PHP calls the service).
//   php examples/http/client.php [HOST:PORT | http://HOST:PORT]     (default: $KIN_HTTP)
// The server's HTTP port must be on (--http_listen). Checks: /healthz; RegisterSkeleton of an
// inline planar 2-link URDF (l1 = 0.8 m, l2 = 0.5 m) twice (same content-addressed id);
// ForwardKinematics and ComputeJacobian against the closed form to 1e-9; SolveIk to a reachable
// target, verified by the closed-form FK of the answer; the error statuses (unknown id -> 404 /
// NOT_FOUND naming the id, malformed JSON and an unknown field -> 400 / INVALID_ARGUMENT,
// unknown method -> 501 / UNIMPLEMENTED, a grpc-timeout that does not parse -> 400, a deadline
// too short for the work -> 504 / DEADLINE_EXCEEDED); x-request-id echoed; /metrics counts the
// calls. Exit status 0 when every check passed, 1 at the first mismatch.

declare(strict_types=1);

const L1 = 0.8;
const L2 = 0.5;
const FK_OK = 'grpc_server_handled_total{grpc_code="OK",grpc_method="ForwardKinematics",'
    . 'grpc_service="kinematics.v1.Kinematics",grpc_type="unary"}';

final class Mismatch extends Exception {}

function check(bool $condition, string $what): void {
    if (!$condition) throw new Mismatch($what);
}

function ok(string $what): void {
    echo "client.php: ok: $what\n";
}

// An HTTP exchange: [status, decoded JSON body (or the raw text when not JSON), headers].
final class Kinematics {
    public function __construct(private string $base) {}

    // POST /v1/$method with $body (an array encoded as JSON, or a raw string); throws Mismatch
    // when there is no answer.
    public function call(string $method, array|string $body, array $headers = []): array {
        $json = is_string($body) ? $body
            : json_encode($body, JSON_THROW_ON_ERROR | JSON_PRESERVE_ZERO_FRACTION);
        return $this->exchange("/v1/$method", $json, array_merge(['Content-Type: application/json'], $headers));
    }

    public function get(string $path): array {
        return $this->exchange($path, null, []);
    }

    private function exchange(string $path, ?string $post, array $headers): array {
        $h = curl_init($this->base . $path);
        $answer_headers = [];
        curl_setopt_array($h, [
            CURLOPT_RETURNTRANSFER => true,
            CURLOPT_TIMEOUT => 30,
            CURLOPT_HTTPHEADER => $headers,
            CURLOPT_HEADERFUNCTION => function ($h, string $line) use (&$answer_headers): int {
                $parts = explode(':', $line, 2);
                if (count($parts) === 2) $answer_headers[strtolower(trim($parts[0]))] = trim($parts[1]);
                return strlen($line);
            },
        ]);
        if ($post !== null) {
            curl_setopt($h, CURLOPT_POST, true);
            curl_setopt($h, CURLOPT_POSTFIELDS, $post);
        }
        $text = curl_exec($h);
        if ($text === false) throw new Mismatch("no answer from {$this->base}$path: " . curl_error($h));
        $status = curl_getinfo($h, CURLINFO_RESPONSE_CODE);
        curl_close($h);
        $decoded = json_decode($text, true);
        return [$status, $decoded ?? $text, $answer_headers];
    }
}

// The last answer must be HTTP $status with the JSON {"code": $code, "message": string, ...}.
function expect_error(array $answer, int $status, int $code, string $what): array {
    [$got, $body] = $answer;
    check($got === $status && is_array($body) && ($body['code'] ?? null) === $code
          && is_string($body['message'] ?? null),
          "$what: HTTP $got " . json_encode($body) . ", want HTTP $status with code $code");
    return $body;
}

function expect_ok(array $answer, string $what): array {
    [$got, $body] = $answer;
    check($got === 200 && is_array($body), "$what: HTTP $got " . json_encode($body));
    return $body;
}

function max_diff(array $got, array $want): float {
    check(count($got) === count($want), count($got) . ' values, want ' . count($want));
    $d = 0.0;
    foreach ($want as $i => $w) $d = max($d, abs($got[$i] - $w));
    return $d;
}

function tip(float $q1, float $q2): array {
    return [L1 * cos($q1) + L2 * cos($q1 + $q2), L1 * sin($q1) + L2 * sin($q1 + $q2)];
}

function run(string $base): void {
    $kin = new Kinematics($base);
    [$status, $text] = $kin->get('/healthz');
    check($status === 200 && is_string($text) && str_starts_with($text, 'SERVING'), "/healthz: $status");
    ok('GET /healthz: 200 SERVING');

    $urdf = "<robot name='http_2link'><link name='base'/><link name='link1'/><link name='link2'/><link name='tip'/>"
        . "<joint name='q1' type='continuous'><parent link='base'/><child link='link1'/><axis xyz='0 0 1'/></joint>"
        . "<joint name='q2' type='continuous'><parent link='link1'/><child link='link2'/>"
        . "<origin xyz='" . L1 . " 0 0'/><axis xyz='0 0 1'/></joint>"
        . "<joint name='t' type='fixed'><parent link='link2'/><child link='tip'/><origin xyz='" . L2 . " 0 0'/></joint>"
        . "</robot>";
    $reg = expect_ok($kin->call('RegisterSkeleton', ['source' => ['urdf' => $urdf]]), 'RegisterSkeleton');
    $id = $reg['info']['skeleton_id'];
    check(preg_match('/^[0-9a-f]{64}$/', $id) === 1, "RegisterSkeleton: skeleton_id '$id' is not 64 hex digits");
    check($reg['info']['nq'] === 2 && $reg['info']['joint_names'] === ['q1', 'q2'],
          'RegisterSkeleton: want nq 2, joints q1 q2: ' . json_encode($reg));
    $again = expect_ok($kin->call('RegisterSkeleton', ['source' => ['urdf' => $urdf]]), 'RegisterSkeleton again');
    check($again['already_registered'] === true && $again['info']['skeleton_id'] === $id,
          'RegisterSkeleton again: want already_registered and the same id: ' . json_encode($again));
    ok('RegisterSkeleton: id ' . substr($id, 0, 12) . '..., nq 2; again: same id');

    $fk_count = function () use ($kin): float {
        [, $metrics] = $kin->get('/metrics');
        foreach (explode("\n", (string)$metrics) as $line) {
            if (str_starts_with($line, FK_OK . ' ')) return (float)substr($line, strlen(FK_OK) + 1);
        }
        return 0.0;
    };
    [$q1, $q2] = [0.4, 0.9];
    $before = $fk_count();
    $answer = $kin->call('ForwardKinematics',
        ['skeleton_id' => $id, 'configurations' => [$q1, $q2], 'frames' => ['tip']],
        ['x-request-id: php-example-fk']);
    $fk = expect_ok($answer, 'ForwardKinematics');
    [$x, $y] = tip($q1, $q2);
    $half = ($q1 + $q2) / 2;
    $want = [$x, $y, 0.0, cos($half), 0.0, 0.0, sin($half)];  // x y z qw qx qy qz
    check($fk['pose_size'] === 7, 'ForwardKinematics: pose_size ' . $fk['pose_size']);
    $d = max_diff($fk['poses'], $want);
    check($d <= 1e-9, 'ForwardKinematics: ' . json_encode($fk['poses']) . " differs from the closed form by $d");
    check(($answer[2]['x-request-id'] ?? '') === 'php-example-fk', 'ForwardKinematics: x-request-id not echoed');
    $after = $fk_count();
    check($after >= $before + 1, "/metrics: ForwardKinematics OK count $before -> $after");
    ok(sprintf('ForwardKinematics: tip = closed form (max diff %.1e); x-request-id echoed; /metrics %g -> %g',
               $d, $before, $after));

    // lowerCamel names are accepted as well as the .proto names; answers use the .proto names.
    $jac = expect_ok($kin->call('ComputeJacobian',
        ['skeletonId' => $id, 'configuration' => [$q1, $q2], 'frame' => 'tip']), 'ComputeJacobian');
    [$s1, $c1, $s12, $c12] = [sin($q1), cos($q1), sin($q1 + $q2), cos($q1 + $q2)];
    $want = [-L1 * $s1 - L2 * $s12, -L2 * $s12,  // vx
             L1 * $c1 + L2 * $c12, L2 * $c12,    // vy
             0, 0, 0, 0, 0, 0,                   // vz, wx, wy
             1, 1];                              // wz
    check($jac['rows'] === 6 && $jac['cols'] === 2, "ComputeJacobian: {$jac['rows']} x {$jac['cols']}");
    $d = max_diff($jac['jacobian'], $want);
    check($d <= 1e-9, 'ComputeJacobian: ' . json_encode($jac['jacobian']) . " differs from the closed form by $d");
    ok(sprintf('ComputeJacobian: 6 x 2 = closed form (max diff %.1e)', $d));

    $target = [0.9, 0.4];
    $ik = expect_ok($kin->call('SolveIk', [
        'skeleton_id' => $id,
        'options' => ['position_tolerance' => 1e-12, 'random_seed' => '7'],  // uint64: a JSON string
        'problems' => [['seed' => [0.2, 0.8],
                        'targets' => [['frame' => 'tip',
                                       'position' => ['x' => $target[0], 'y' => $target[1], 'z' => 0.0]]]]],
    ]), 'SolveIk');
    $r = $ik['results'][0];
    check($r['converged'] === true && $r['stop_reason'] === 'STOP_REASON_CONVERGED',
          'SolveIk: not converged: ' . json_encode($r));
    $q = $r['configuration'];
    $d = max_diff(tip($q[0], $q[1]), $target);
    check($d <= 1e-9, 'SolveIk: closed-form FK of ' . json_encode($q) . " misses the target by $d");
    ok('SolveIk: q = ' . json_encode($q) . sprintf(', closed-form FK reaches (0.9, 0.4) (max diff %.1e)', $d));

    $unknown = str_repeat('deadbeef', 8);
    $body = expect_error($kin->call('ForwardKinematics', ['skeleton_id' => $unknown, 'configurations' => [0.0, 0.0]]),
                         404, 5, 'unknown skeleton id');
    check(($body['status'] ?? '') === 'NOT_FOUND' && str_contains($body['message'], $unknown),
          'unknown skeleton id: the message does not name the id: ' . json_encode($body));
    ok('unknown skeleton id: 404, code 5 NOT_FOUND, message names the id');

    expect_error($kin->call('ForwardKinematics', '{"skeleton_id": '), 400, 3, 'malformed JSON');
    $body = expect_error($kin->call('ForwardKinematics', ['skeleton_id' => $id, 'configurationz' => [0.0, 0.0]]),
                         400, 3, 'unknown field');
    check(str_contains($body['message'], 'configurationz'), 'unknown field: not named: ' . json_encode($body));
    ok('malformed JSON, unknown field: 400, code 3 INVALID_ARGUMENT');

    expect_error($kin->call('Teleport', '{}'), 501, 12, 'unknown method');
    ok('unknown method: 501, code 12 UNIMPLEMENTED');

    expect_error($kin->call('GetServerInfo', '{}', ['grpc-timeout: soon']), 400, 3, 'grpc-timeout: soon');
    // A deadline shorter than the work: 200 problems with an orientation a planar arm cannot
    // reach (each ends STALLED after its restarts, ~5 ms) under grpc-timeout: 50m (50 ms).
    $problem = ['targets' => [['frame' => 'tip', 'position' => ['x' => 0.9, 'y' => 0.4],
                               'orientation' => ['w' => sqrt(0.5), 'x' => sqrt(0.5)]]]];
    expect_error($kin->call('SolveIk', ['skeleton_id' => $id, 'options' => ['timeout_ms' => 5000],
                                        'problems' => array_fill(0, 200, $problem)],
                            ['grpc-timeout: 50m']),
                 504, 4, 'grpc-timeout: 50m on a long batch');
    ok('grpc-timeout: soon: 400; grpc-timeout: 50m on a ~1 s batch: 504, code 4');
}

$addr = $argv[1] ?? (getenv('KIN_HTTP') ?: '');
if ($addr === '') {
    fwrite(STDERR, "client.php: give the server's HTTP address (HOST:PORT) or set KIN_HTTP\n");
    exit(2);
}
if (!extension_loaded('curl')) {
    fwrite(STDERR, "client.php: the PHP curl extension is missing (apt install php-curl)\n");
    exit(2);
}
$base = preg_match('#^https?://#', $addr) ? rtrim($addr, '/') : "http://$addr";
try {
    run($base);
} catch (Mismatch | JsonException | TypeError $e) {
    fwrite(STDERR, 'client.php: FAIL: ' . $e->getMessage() . "\n");
    exit(1);
}
echo "client.php: PASS (all checks against $base)\n";
