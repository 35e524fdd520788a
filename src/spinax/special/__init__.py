"""Special functions in JAX: Jacobi elliptic functions, elliptic integrals. Being written."""
