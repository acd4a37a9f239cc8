//! Generic FMI 2.0 co-simulation layer. Knows nothing of drill strings.
