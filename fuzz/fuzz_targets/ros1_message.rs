//! Any bytes as a ROS 1 message of each type bfuse converts: converted or refused, never a
//! panic; and what converts comes back to the same CDR through ROS 1 (CDR has no `seq`, so
//! CDR → ROS 1 → CDR is exact).

#![no_main]

use libfuzzer_sys::fuzz_target;
use trace::ros1;

fuzz_target!(|bytes: &[u8]| {
    for t in ros1::TYPES {
        if let Ok(cdr) = ros1::to_cdr(t, bytes) {
            let back = ros1::from_cdr(t, &cdr).expect("CDR bfuse wrote converts back");
            assert_eq!(ros1::to_cdr(t, &back).as_ref(), Ok(&cdr));
        }
    }
});
