// SPDX-License-Identifier: Apache-2.0

// Command kinematics-example: a Go client of kinematics.v1.Kinematics that checks its answers.
//
// Health check, RegisterSkeleton (an inline planar 2-link URDF, links 1.0 m and 0.7 m),
// ForwardKinematics against the closed form, ComputeJacobian against the closed form, SolveIk
// (FK of the answer reaches the target), one IkSession round trip, and the NOT_FOUND and
// INVALID_ARGUMENT paths with their exact gRPC codes. Exits 1 when any check fails.
//
// Built in GOPATH mode against Debian's packages (see README.md and run.sh):
//
//	kinematics-example --server=127.0.0.1:50051
package main

import (
	"context"
	"flag"
	"fmt"
	"io"
	"math"
	"os"
	"strings"
	"time"

	"google.golang.org/grpc"
	"google.golang.org/grpc/codes"
	healthpb "google.golang.org/grpc/health/grpc_health_v1"
	"google.golang.org/grpc/status"

	pb "kinematics/gen/go/kinematics/v1"
)

// l1, l2: the link lengths of the URDF below (metres).
const l1, l2 = 1.0, 0.7

const urdf = `<?xml version="1.0"?>
<robot name="go_example_2link">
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
`

var failures int

func check(ok bool, format string, args ...interface{}) {
	msg := fmt.Sprintf(format, args...)
	if ok {
		fmt.Println("ok   ", msg)
	} else {
		fmt.Println("FAIL ", msg)
		failures++
	}
}

// tipXY: the closed-form position of the tip.
func tipXY(q1, q2 float64) (float64, float64) {
	return l1*math.Cos(q1) + l2*math.Cos(q1+q2), l1*math.Sin(q1) + l2*math.Sin(q1+q2)
}

func call() (context.Context, context.CancelFunc) {
	return context.WithTimeout(context.Background(), 5*time.Second)
}

// fkTip: the tip's pose (x y z qw qx qy qz) at q.
func fkTip(c pb.KinematicsClient, id string, q []float64) ([]float64, error) {
	ctx, cancel := call()
	defer cancel()
	r, err := c.ForwardKinematics(ctx, &pb.ForwardKinematicsRequest{
		SkeletonRef:    &pb.ForwardKinematicsRequest_SkeletonId{SkeletonId: id},
		Configurations: q,
		Frames:         []string{"tip"},
	})
	if err != nil {
		return nil, err
	}
	if r.GetPoseSize() != 7 || len(r.GetPoses()) != 7 {
		return nil, fmt.Errorf("pose_size %d, %d values", r.GetPoseSize(), len(r.GetPoses()))
	}
	return r.GetPoses(), nil
}

// expectCode: err is a gRPC status with `want` and a message containing `contains`.
func expectCode(what string, err error, want codes.Code, contains string) {
	st, _ := status.FromError(err)
	check(err != nil && st.Code() == want && strings.Contains(st.Message(), contains),
		"%s: %v (want %v, message containing %q): %q", what, st.Code(), want, contains, st.Message())
}

func run(c pb.KinematicsClient, h healthpb.HealthClient) error {
	// Health.
	{
		ctx, cancel := call()
		r, err := h.Check(ctx, &healthpb.HealthCheckRequest{Service: "kinematics.v1.Kinematics"})
		cancel()
		if err != nil {
			return fmt.Errorf("health: %w", err)
		}
		check(r.GetStatus() == healthpb.HealthCheckResponse_SERVING, "health: %v", r.GetStatus())
	}

	// RegisterSkeleton.
	var id string
	{
		ctx, cancel := call()
		r, err := c.RegisterSkeleton(ctx, &pb.RegisterSkeletonRequest{
			Source: &pb.SkeletonSource{Kind: &pb.SkeletonSource_Urdf{Urdf: urdf}},
		})
		cancel()
		if err != nil {
			return fmt.Errorf("register: %w", err)
		}
		info := r.GetInfo()
		id = info.GetSkeletonId()
		check(len(id) == 64 && info.GetNq() == 2 && info.GetNv() == 2,
			"register: id %s, nq %d, nv %d, joints %v", id, info.GetNq(), info.GetNv(), info.GetJointNames())
	}

	// ForwardKinematics against the closed form (a rotation about z by q1 + q2).
	q1, q2 := 0.5, 0.8
	{
		p, err := fkTip(c, id, []float64{q1, q2})
		if err != nil {
			return fmt.Errorf("fk: %w", err)
		}
		x, y := tipXY(q1, q2)
		half := (q1 + q2) / 2
		errPos := math.Hypot(p[0]-x, p[1]-y) + math.Abs(p[2])
		errRot := math.Abs(p[3]-math.Cos(half)) + math.Abs(p[4]) + math.Abs(p[5]) + math.Abs(p[6]-math.Sin(half))
		check(errPos < 1e-9 && errRot < 1e-9, "fk: tip (%.6f, %.6f, %.6f), closed form (%.6f, %.6f, 0)",
			p[0], p[1], p[2], x, y)
	}

	// ComputeJacobian against the closed form, both columns:
	// d(x, y)/dq1 = (-y, x), d(x, y)/dq2 = (-l2 sin(q1+q2), l2 cos(q1+q2)), angular z 1.
	{
		ctx, cancel := call()
		r, err := c.ComputeJacobian(ctx, &pb.ComputeJacobianRequest{
			SkeletonRef:   &pb.ComputeJacobianRequest_SkeletonId{SkeletonId: id},
			Configuration: []float64{q1, q2},
			Frame:         "tip",
		})
		cancel()
		if err != nil {
			return fmt.Errorf("jacobian: %w", err)
		}
		rows, cols, J := int(r.GetRows()), int(r.GetCols()), r.GetJacobian()
		check(rows == 6 && cols == 2 && len(J) == 12, "jacobian: %d x %d", rows, cols)
		if len(J) == 12 {
			at := func(i, j int) float64 { return J[i*cols+j] }
			x, y := tipXY(q1, q2)
			want := [2][6]float64{
				{-y, x, 0, 0, 0, 1},
				{-l2 * math.Sin(q1+q2), l2 * math.Cos(q1+q2), 0, 0, 0, 1},
			}
			for j := 0; j < 2; j++ {
				worst := 0.0
				for i := 0; i < 6; i++ {
					worst = math.Max(worst, math.Abs(at(i, j)-want[j][i]))
				}
				check(worst < 1e-9, "jacobian column %d: (%.6f, %.6f, %.6f, %.6f, %.6f, %.6f), worst difference %.2g",
					j, at(0, j), at(1, j), at(2, j), at(3, j), at(4, j), at(5, j), worst)
			}
		}
	}

	// SolveIk: a reachable target (the tip at q = (0.3, 1.1)), from another seed.
	tx, ty := tipXY(0.3, 1.1)
	target := &pb.IkTarget{Frame: "tip", Position: &pb.Vector3{X: tx, Y: ty}}
	{
		ctx, cancel := call()
		r, err := c.SolveIk(ctx, &pb.SolveIkRequest{
			SkeletonRef: &pb.SolveIkRequest_SkeletonId{SkeletonId: id},
			Options:     &pb.IkOptions{Method: pb.IkMethod_IK_METHOD_DAMPED_LEAST_SQUARES, TimeoutMs: 200},
			Problems:    []*pb.IkProblem{{Seed: []float64{0.1, 0.2}, Targets: []*pb.IkTarget{target}}},
		})
		cancel()
		if err != nil {
			return fmt.Errorf("solve_ik: %w", err)
		}
		if len(r.GetResults()) != 1 {
			return fmt.Errorf("solve_ik: %d results", len(r.GetResults()))
		}
		res := r.GetResults()[0]
		q := res.GetConfiguration()
		check(res.GetConverged() && len(q) == 2, "solve_ik: converged %v, method %v, q %v",
			res.GetConverged(), res.GetMethod(), q)
		if len(q) == 2 {
			p, err := fkTip(c, id, q)
			if err != nil {
				return fmt.Errorf("fk of the ik answer: %w", err)
			}
			d := math.Hypot(p[0]-tx, p[1]-ty)
			check(d < 1e-4, "solve_ik: FK of the answer is %.3g m from the target", d)
		}
	}

	// IkSession: open and read `opened`, send one target and read its answer, half-close, read
	// the end of the stream (OK).
	{
		ctx, cancel := context.WithTimeout(context.Background(), 10*time.Second)
		defer cancel()
		s, err := c.IkSession(ctx)
		if err != nil {
			return fmt.Errorf("ik_session: %w", err)
		}
		if err := s.Send(&pb.IkSessionRequest{Kind: &pb.IkSessionRequest_Open{Open: &pb.IkSessionOpen{
			SkeletonRef: &pb.IkSessionOpen_SkeletonId{SkeletonId: id},
			Seed:        []float64{0.2, 1.0},
		}}}); err != nil {
			return fmt.Errorf("ik_session open: %w", err)
		}
		opened, err := s.Recv()
		if err != nil {
			return fmt.Errorf("ik_session opened: %w", err)
		}
		check(opened.GetOpened().GetSkeletonId() == id && opened.GetResult() == nil,
			"ik_session: opened on %s", opened.GetOpened().GetSkeletonId())
		if err := s.Send(&pb.IkSessionRequest{Kind: &pb.IkSessionRequest_Targets{Targets: &pb.IkSessionTargets{
			Targets: []*pb.IkTarget{target}, Sequence: 7,
		}}}); err != nil {
			return fmt.Errorf("ik_session targets: %w", err)
		}
		answer, err := s.Recv()
		if err != nil {
			return fmt.Errorf("ik_session answer: %w", err)
		}
		res := answer.GetResult()
		check(answer.GetSequence() == 7 && res.GetConverged() && len(res.GetConfiguration()) == 2,
			"ik_session: sequence %d, converged %v, q %v", answer.GetSequence(), res.GetConverged(), res.GetConfiguration())
		if q := res.GetConfiguration(); len(q) == 2 {
			x, y := tipXY(q[0], q[1])
			d := math.Hypot(x-tx, y-ty)
			check(d < 1e-4, "ik_session: closed-form FK of the answer is %.3g m from the target", d)
		}
		// Half-close: the server then ends the call with OK, seen as io.EOF.
		if err := s.CloseSend(); err != nil {
			return fmt.Errorf("ik_session close: %w", err)
		}
		_, err = s.Recv()
		check(err == io.EOF, "ik_session: stream closed cleanly (%v)", err)
	}

	// NOT_FOUND: an id nobody registered.
	{
		_, err := fkTip(c, strings.Repeat("0", 64), []float64{0, 0})
		expectCode("unknown skeleton id", err, codes.NotFound, "is not registered")
	}

	// INVALID_ARGUMENT: 3 configuration values for nq = 2.
	{
		_, err := fkTip(c, id, []float64{0, 0, 0})
		expectCode("wrong configuration size", err, codes.InvalidArgument, "configurations")
	}
	return nil
}

func main() {
	server := flag.String("server", "", "server address (default $KIN_SERVER, else 127.0.0.1:50051)")
	flag.Parse()
	addr := *server
	if addr == "" {
		addr = os.Getenv("KIN_SERVER")
	}
	if addr == "" {
		addr = "127.0.0.1:50051"
	}

	// grpc-go 1.33 (Debian 12) has no credentials/insecure: WithInsecure is its plaintext option.
	ctx, cancel := context.WithTimeout(context.Background(), 10*time.Second)
	conn, err := grpc.DialContext(ctx, addr, grpc.WithInsecure(), grpc.WithBlock())
	cancel()
	if err != nil {
		fmt.Fprintf(os.Stderr, "kinematics-example: cannot connect to %s: %v\n", addr, err)
		os.Exit(1)
	}
	defer conn.Close()

	if err := run(pb.NewKinematicsClient(conn), healthpb.NewHealthClient(conn)); err != nil {
		fmt.Println("FAIL ", err)
		failures++
	}
	if failures > 0 {
		fmt.Printf("%d check(s) failed\n", failures)
		conn.Close()
		os.Exit(1)
	}
	fmt.Println("all checks passed")
}
