//! The simulation core and its CLI: the layering of the source, the paper's numbers from `design`, scenarios and their
//! errors, the session's exact arcs and faults, the derivative filter and the stability
//! property, the lock-step Monte Carlo lanes. One test binary for all of it (each binary links
//! the whole crate).

mod architecture;
mod arrival;
mod cli;
mod design_property;
mod lanes;
mod mechanics;
mod planning;
mod planning_brute_force;
mod polyfit;
mod scenarios;
mod session;
mod steering3d;
mod teaching;
