"""Hard cases: stiff, index-2, long, switching and random problems that must stay numerically sound."""
