volScalarField rAU(1.0/UEqn.A());
surfaceScalarField rAUf("rAUf", fvc::interpolate(rAU));
volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

surfaceScalarField phiHbyA
(
    "phiHbyA",
    fvc::flux(HbyA) + voidfractionf*rAUf*fvc::ddtCorr(U, phi)
);

if (p.needReference())
{
    adjustPhi(phiHbyA, U, p);
}

// -alpha grad p in the momentum equation: the face coefficient of grad p
surfaceScalarField Dp("Dp", voidfractionf*rAUf);

// Update the pressure BCs to ensure flux consistency
constrainPressure(p, U, phiHbyA, Dp);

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

p.relax();

U = HbyA - rAU*voidfraction*fvc::grad(p);
U.correctBoundaryConditions();
