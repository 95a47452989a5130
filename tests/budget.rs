//! The report's per-vertex error against cost (`vitreous::stability::attempt`): with the full
//! budget every solvable instance of a row is solved within the row's bound, as the stability table
//! says; a budget of one iteration solves fewer of the iterative rows.
use vitreous::stability::{self, Expect};
use vitreous_core::SolveOptions;

#[test]
fn the_full_budget_meets_the_table_and_one_iteration_does_not() {
    let cases = stability::cases();
    let case = cases
        .iter()
        .find(|c| c.name == "random_slab")
        .expect("the random slab row");
    let inst: Vec<_> = stability::instances(case, stability::SEED)
        .into_iter()
        .filter(|i| i.expect == Expect::Solvable)
        .collect();
    let full = SolveOptions::default();
    let one = SolveOptions {
        max_iterations: 1,
        ..SolveOptions::default()
    };
    let (mut solved_full, mut solved_one) = (0, 0);
    for i in &inst {
        let a = stability::attempt(i, &full).expect("a solvable instance");
        let miss = a.miss_f64.expect("solved with the full budget");
        assert!(miss <= case.f64_bound, "miss {miss:e}");
        solved_full += 1;
        if stability::attempt(i, &one)
            .and_then(|a| a.miss_f64)
            .is_some_and(|m| m <= case.f64_bound)
        {
            solved_one += 1;
        }
    }
    assert!(solved_full > 100);
    assert!(
        solved_one < solved_full,
        "one iteration solved {solved_one} of {solved_full}"
    );
}
