volScalarField rAU(1.0/UEqn.A());
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

// Face conductance kf of the superficial flux alphaPhi = alpha U & Sf and
// the flux predictor: pimpleFoam's linear interpolation, or harmonic for
// packed beds (faceConductance.H)
surfaceScalarField kf("kf", conductance.kf(rAU));
surfaceScalarField phiHbyA("phiHbyA", conductance.phiHbyA(HbyA, rAU, kf));

if (p.needReference())
{
    adjustPhi(phiHbyA, U, p);
}

// -alpha grad p in the momentum equation: the face coefficient of grad p in
// the interstitial flux phi
surfaceScalarField Dp("Dp", kf/voidfractionf);

// Update the pressure BCs to ensure flux consistency
constrainPressure(p, U, phiHbyA, Dp);

// Non-orthogonal pressure corrector loop
while (pimple.correctNonOrthogonal())
{
    // d(alpha)/dt + div(alphaf phi) = 0 with phi = phiHbyA - Dp snGrad(p) |Sf|
    fvScalarMatrix pEqn
    (
        fvm::laplacian(voidfractionf*Dp, p)
     ==
        ddtVoidfraction + fvc::div(voidfractionf*phiHbyA)
    );

    pEqn.setReference(pRefCell, pRefValue);

    pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

    if (pimple.finalNonOrthogonalIter())
    {
        phi = phiHbyA - pEqn.flux()/voidfractionf;
    }
}

alphaPhi = voidfractionf*phi;

#include "continuityErrs.H"

// Explicitly relax pressure for momentum corrector
p.relax();

conductance.correctU(HbyA, rAU, phiHbyA, kf);
U.correctBoundaryConditions();
fvOptions.correct(U);
