//! When to stop growing the tree, after OMPL's `PlannerTerminationCondition`: a condition the
//! caller hands to [`super::Planner::solve`], checked before every iteration, combinable, with
//! a time limit measured on its own clock from the start of `solve`.

use super::components::Stop;
use crate::scenario::{Budget, Mode};
use std::sync::Arc;

/// What a termination condition looks at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Progress {
    /// Iterations so far (over every `solve` call on this planner).
    pub iterations: u64,
    pub nodes: u64,
    /// Whether a goal node has been found.
    pub solved: bool,
    /// Seconds since this `solve` started.
    pub elapsed: f64,
}

/// A caller's own test, for example a cancel flag.
pub type Condition = Arc<dyn Fn(&Progress) -> bool + Send + Sync>;

/// A termination condition.
#[derive(Clone)]
pub enum Termination {
    /// Stop at the first goal node.
    FirstSolution,
    /// Stop once this many iterations have run.
    Iterations(u64),
    /// Stop once the tree holds this many nodes.
    Nodes(u64),
    /// Stop once this many seconds have passed in `solve`.
    Seconds(f64),
    /// Stop when the caller's test says so.
    Condition(Condition),
    /// Stop at the first of these that holds (checked in order).
    Any(Vec<Termination>),
}

impl std::fmt::Debug for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Termination::FirstSolution => write!(f, "FirstSolution"),
            Termination::Iterations(n) => write!(f, "Iterations({n})"),
            Termination::Nodes(n) => write!(f, "Nodes({n})"),
            Termination::Seconds(s) => write!(f, "Seconds({s})"),
            Termination::Condition(_) => write!(f, "Condition(..)"),
            Termination::Any(v) => f.debug_tuple("Any").field(v).finish(),
        }
    }
}

impl Termination {
    /// A scenario's mode and budget: the first solution (in first-solution mode), then the
    /// iteration, node and time budgets.
    pub fn from_budget(mode: Mode, budget: &Budget) -> Termination {
        let mut any = Vec::new();
        if mode == Mode::FirstSolution {
            any.push(Termination::FirstSolution);
        }
        any.extend(budget.iterations.map(Termination::Iterations));
        any.extend(budget.nodes.map(Termination::Nodes));
        any.extend(budget.seconds.map(Termination::Seconds));
        Termination::Any(any)
    }

    /// Why to stop now, or `None` to go on.
    pub fn check(&self, p: &Progress) -> Option<Stop> {
        match self {
            Termination::FirstSolution => p.solved.then_some(Stop::Solved),
            Termination::Iterations(n) => (p.iterations >= *n).then_some(Stop::IterationBudget),
            Termination::Nodes(n) => (p.nodes >= *n).then_some(Stop::NodeBudget),
            Termination::Seconds(s) => (p.elapsed >= *s).then_some(Stop::TimeBudget),
            Termination::Condition(f) => f(p).then_some(Stop::Condition),
            Termination::Any(v) => v.iter().find_map(|t| t.check(p)),
        }
    }

    /// Whether checking needs the clock (reading it costs, so it is read only then).
    pub fn timed(&self) -> bool {
        match self {
            Termination::Seconds(_) | Termination::Condition(_) => true,
            Termination::Any(v) => v.iter().any(Termination::timed),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(iterations: u64, nodes: u64, solved: bool, elapsed: f64) -> Progress {
        Progress {
            iterations,
            nodes,
            solved,
            elapsed,
        }
    }

    #[test]
    fn each_condition_and_the_first_that_holds() {
        assert_eq!(
            Termination::FirstSolution.check(&at(0, 1, true, 0.0)),
            Some(Stop::Solved)
        );
        assert_eq!(Termination::FirstSolution.check(&at(9, 9, false, 9.0)), None);
        assert_eq!(Termination::Iterations(5).check(&at(4, 0, false, 0.0)), None);
        assert_eq!(
            Termination::Iterations(5).check(&at(5, 0, false, 0.0)),
            Some(Stop::IterationBudget)
        );
        assert_eq!(
            Termination::Nodes(3).check(&at(0, 3, false, 0.0)),
            Some(Stop::NodeBudget)
        );
        assert_eq!(Termination::Seconds(0.5).check(&at(0, 0, false, 0.4)), None);
        assert_eq!(
            Termination::Seconds(0.5).check(&at(0, 0, false, 0.5)),
            Some(Stop::TimeBudget)
        );
        let budget = Budget {
            iterations: Some(10),
            nodes: Some(4),
            seconds: None,
        };
        let t = Termination::from_budget(Mode::FirstSolution, &budget);
        // Solved and over the node budget: the solution is the reason given.
        assert_eq!(t.check(&at(2, 4, true, 0.0)), Some(Stop::Solved));
        assert_eq!(t.check(&at(10, 4, false, 0.0)), Some(Stop::IterationBudget));
        assert_eq!(t.check(&at(3, 2, false, 1e9)), None, "no time budget was given");
        assert!(!t.timed());
        let anytime = Termination::from_budget(Mode::Anytime, &budget);
        assert_eq!(anytime.check(&at(2, 1, true, 0.0)), None, "anytime runs its budget");
    }

    #[test]
    fn a_callers_condition_stops_the_run() {
        let flag = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let f = flag.clone();
        let t = Termination::Any(vec![
            Termination::Iterations(100),
            Termination::Condition(Arc::new(move |_| f.load(std::sync::atomic::Ordering::Relaxed))),
        ]);
        assert!(t.timed());
        assert_eq!(t.check(&at(1, 1, false, 0.0)), None);
        flag.store(true, std::sync::atomic::Ordering::Relaxed);
        assert_eq!(t.check(&at(1, 1, false, 0.0)), Some(Stop::Condition));
    }
}
