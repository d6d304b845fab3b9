// OMPL 1.5's control::RRT on the six-disc kinematic-car map of scenarios/bench/six_discs.ron:
// the peer `prrt bench` is compared with (docs/BENCHMARKS.md, tools/ompl_compare.sh) and that
// tests/ompl_interop.rs checks prrt's tree size at first solution against.
//
//   six_discs first RUNS [SEED]            one row per run: time to first solution
//   six_discs growth RUNS SECONDS [SEED]   one row per run: the goal never satisfied, fixed time
//
// Output (CSV, header first): mode,run,cpu_seconds,wall_seconds,states,solved
// cpu_seconds is the planning thread's CPU time inside solve(); states is the number of tree
// vertices (start included). The world and operation order are those of
// tests/data/README.md: 20 m x 20 m, start (2, 2, 0), goal disc (18, 18) r 0.5 (strictly
// inside), a point at distance <= r from a disc centre is in collision, unicycle steps of 0.1 s
// integrated exactly, controls v in [0.2, 1], k in [-2, 2], 1..10 steps, SE(2) distance
// |dxy| + 0.5 |dyaw|, goal bias 0.05. The goal sample is a random state in the goal region.
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>

namespace ob = ompl::base;
namespace oc = ompl::control;
using SE2 = ob::SE2StateSpace::StateType;

struct Disc {
    double x, y, r;
};
static const Disc DISCS[] = {{6, 4, 2}, {4, 10, 2}, {10, 8, 2.5}, {15, 5, 2}, {9, 15, 2}, {14, 12, 2}};

/// The goal disc; sampleGoal gives a random state in it. `never` makes it unreachable (growth).
class DiscGoal : public ob::GoalSampleableRegion {
public:
    DiscGoal(const ob::SpaceInformationPtr &si, double x, double y, double r, bool never)
        : ob::GoalSampleableRegion(si), x_(x), y_(y), never_(never) {
        setThreshold(r);
    }
    double distanceGoal(const ob::State *s) const override {
        auto *p = s->as<SE2>();
        double dx = p->getX() - x_, dy = p->getY() - y_;
        return std::sqrt(dx * dx + dy * dy);
    }
    bool isSatisfied(const ob::State *s, double *distance) const override {
        bool in = ob::GoalRegion::isSatisfied(s, distance);
        return in && !never_;
    }
    bool isSatisfied(const ob::State *s) const override { return isSatisfied(s, nullptr); }
    void sampleGoal(ob::State *s) const override {
        double r = threshold_ * std::sqrt(rng_.uniform01());
        double a = rng_.uniformReal(-M_PI, M_PI);
        auto *p = s->as<SE2>();
        p->setXY(x_ + r * std::cos(a), y_ + r * std::sin(a));
        p->setYaw(rng_.uniformReal(-M_PI, M_PI));
    }
    unsigned int maxSampleCount() const override { return UINT_MAX; }

private:
    double x_, y_;
    bool never_;
    mutable ompl::RNG rng_;
};

/// `remainder(a, 2 pi)` mapped into [-pi, pi).
static double wrap(double a) {
    double v = std::remainder(a, 2.0 * M_PI);
    if (v < -M_PI)
        v += 2.0 * M_PI;
    else if (v >= M_PI)
        v -= 2.0 * M_PI;
    return v;
}

/// One exact unicycle step of `dt` (OMPL calls it once per propagation step).
class Car : public oc::StatePropagator {
public:
    explicit Car(const oc::SpaceInformationPtr &si) : oc::StatePropagator(si) {}
    void propagate(const ob::State *start, const oc::Control *control, const double dt,
                   ob::State *result) const override {
        const double *u = control->as<oc::RealVectorControlSpace::ControlType>()->values;
        auto *s = start->as<SE2>();
        double x = s->getX(), y = s->getY(), yaw = s->getYaw();
        double v = u[0], k = u[1];
        double ds = v * dt, dth = k * ds;
        if (std::fabs(k) > 1e-9) {
            x += (std::sin(yaw + dth) - std::sin(yaw)) / k;
            y -= (std::cos(yaw + dth) - std::cos(yaw)) / k;
        } else {
            x += ds * std::cos(yaw);
            y += ds * std::sin(yaw);
        }
        auto *r = result->as<SE2>();
        r->setXY(x, y);
        r->setYaw(wrap(yaw + dth));
    }
};

static double thread_cpu() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc < 3 || (std::strcmp(argv[1], "first") != 0 && std::strcmp(argv[1], "growth") != 0)) {
        std::fprintf(stderr, "usage: %s first RUNS [SEED] | growth RUNS SECONDS [SEED]\n", argv[0]);
        return 2;
    }
    const bool growth = std::strcmp(argv[1], "growth") == 0;
    const int runs = std::atoi(argv[2]);
    const double seconds = growth && argc > 3 ? std::atof(argv[3]) : 60.0;
    const int seed_arg = growth ? 4 : 3;
    if (argc > seed_arg)
        ompl::RNG::setSeed(std::strtoul(argv[seed_arg], nullptr, 10));
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);

    auto space = std::make_shared<ob::SE2StateSpace>();
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0.0);
    bounds.setHigh(20.0);
    space->setBounds(bounds);
    auto cspace = std::make_shared<oc::RealVectorControlSpace>(space, 2);
    ob::RealVectorBounds cb(2);
    cb.setLow(0, 0.2);
    cb.setHigh(0, 1.0);
    cb.setLow(1, -2.0);
    cb.setHigh(1, 2.0);
    cspace->setBounds(cb);

    std::printf("mode,run,cpu_seconds,wall_seconds,states,solved\n");
    for (int run = 0; run < runs; ++run) {
        auto si = std::make_shared<oc::SpaceInformation>(space, cspace);
        oc::SpaceInformation *raw = si.get();
        si->setStateValidityChecker([raw](const ob::State *s) {
            if (!raw->satisfiesBounds(s))
                return false;
            auto *p = s->as<SE2>();
            for (const Disc &d : DISCS) {
                double dx = p->getX() - d.x, dy = p->getY() - d.y;
                if (dx * dx + dy * dy <= d.r * d.r)
                    return false;
            }
            return true;
        });
        si->setStatePropagator(std::make_shared<Car>(si));
        si->setPropagationStepSize(0.1);
        si->setMinMaxControlDuration(1, 10);
        si->setup();
        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        ob::ScopedState<ob::SE2StateSpace> start(space);
        start->setXY(2.0, 2.0);
        start->setYaw(0.0);
        pdef->addStartState(start);
        pdef->setGoal(std::make_shared<DiscGoal>(si, 18.0, 18.0, 0.5, growth));
        auto planner = std::make_shared<oc::RRT>(si);
        planner->setGoalBias(0.05);
        planner->setProblemDefinition(pdef);
        planner->setup();

        auto ptc = ob::timedPlannerTerminationCondition(seconds);
        double c0 = thread_cpu();
        auto w0 = std::chrono::steady_clock::now();
        ob::PlannerStatus status = planner->solve(ptc);
        double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        double cpu = thread_cpu() - c0;
        ob::PlannerData data(si);
        planner->getPlannerData(data);
        bool solved = status == ob::PlannerStatus::EXACT_SOLUTION;
        std::printf("%s,%d,%.9f,%.9f,%u,%d\n", argv[1], run, cpu, wall, data.numVertices(), solved ? 1 : 0);
    }
    return 0;
}
