//! Post-processing: VIGA correction (eqs 2-3), stencils (eqs 6-7), Butterworth, statistics.
