//! The load evaluation does not allocate per time step (issue 3): strip
//! positions are precomputed, and `StripCar::loads` touches no heap. A
//! counting global allocator checks it on this test's own thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use tornado_guard::physics::aero::StripCar;
use tornado_guard::physics::coefficients::CoefficientSet;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::vortex::VortexModel;
use tornado_guard::physics::wind_field::UniformWind;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn load_evaluation_does_not_allocate() {
    let set: CoefficientSet = serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap();
    let mut encounter: Encounter =
        serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap();
    let car = StripCar::new(&set, 1.225, 80);
    for model in VortexModel::ALL {
        encounter.model = model;
        let kin = encounter.kinematics().unwrap();
        kin.loads(&car, 0.0); // builds the Sullivan table on first use
        let before = allocations();
        let mut sum = 0.0;
        for k in -2000..=2000 {
            let t = k as f64 * 0.01;
            sum += kin.loads(&car, t).f_s + kin.relative_wind(10.0, t).v_a;
        }
        sum += car
            .loads(&UniformWind::from_direction(30.0, 1.0), 33.3, 0.0)
            .f_s;
        assert_eq!(
            allocations() - before,
            0,
            "{model:?}: allocated while evaluating loads"
        );
        assert!(sum.is_finite());
    }
}
