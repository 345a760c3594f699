// Critical time steps (eqs 18-21, tbbm-model.md section 7).  Pure functions.
#ifndef TBBM_TIMESTEP_H
#define TBBM_TIMESTEP_H

#include <cmath>

namespace tbbm {

// Rayleigh wave step of a sphere of radius R, density rho, shear modulus G, Poisson nu.
inline double rayleigh_step(double R, double rho, double G, double nu)
{
  const double pi = 3.14159265358979323846;
  return pi * R * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
}

// Bond step 2 sqrt(m / k) of a mass on a spring of stiffness k (eq 19, with the
// lambda^2 correction of eq 20 implicit in k = E pi R_B^2 / L0).
inline double spring_step(double m, double k) { return 2.0 * std::sqrt(m / k); }

}    // namespace tbbm

#endif
