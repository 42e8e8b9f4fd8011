// Void-fraction weighted momentum (model A, physics.md section 1), written
// for the kinematic pressure p without its hydrostatic part, so that
// alpha g and the hydrostatic part of -alpha grad p cancel; the DEM adds
// buoyancy to the particles. The particle force on the fluid is split into
// the implicit Ksl (U - Us) and the explicit remainder. fvOptions add their
// sources per unit volume of the cell, as in pimpleFoam.

const volScalarField KslByRho("KslByRho", dem.Ksl()/rho);

fvVectorMatrix UEqn
(
    fvm::ddt(voidfraction, U) + fvm::div(alphaPhi, U)
  - fvm::Sp(fvc::ddt(voidfraction) + fvc::div(alphaPhi), U)
  + turbulence->divDevRhoReff(U)
 ==
  - fvm::Sp(KslByRho, U) + KslByRho*dem.Us() - dem.fExplicit()/rho
  + fvOptions(U)
);

UEqn.relax();

fvOptions.constrain(UEqn);

if (pimple.momentumPredictor())
{
    solve(UEqn == -voidfraction*fvc::grad(p));

    fvOptions.correct(U);
}
