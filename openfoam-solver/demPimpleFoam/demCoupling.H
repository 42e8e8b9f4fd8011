/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).

Class
    Foam::demCoupling

Description
    The fluid side of the coupling to the rust-dem DEM library.

    Loads librust_dem.so at run time (dlopen) and talks to it through the C
    ABI of rust_dem.h: hands over the mesh once, then every CFD step passes
    the cell-centred U, grad(p) (and curl(U) when lift is on) and gets back
    the void fraction, the implicit momentum coefficient Ksl, the particle
    velocity average Us and the explicit force (CFDEMcoupling's field names).

    Settings: constant/demProperties, read here with OpenFOAM's reader
    (#include, $var, #eval ...) and handed to the DEM whole, expanded, as
    JSON (dictToJson.H), where it is checked; the solver itself reads the
    'coupling' dictionary below.

    \verbatim
    coupling
    {
        ddtVoidfraction on;         // d(alpha)/dt in continuity (default on)
        voidFractionTimeAveraging 0; // [s] time filter of the void fraction
        laminarSwitch               // optional: nut -> 0 below Re
        {
            Re          2300;       // critical bulk Reynolds number
            patch       inlet;      // bulk velocity = |flux| / area here
            diameter    0.022;      // length of the Reynolds number [m]
        }
        library "path/librust_dem.so";   // optional (or $RUST_DEM_LIBRARY)
    }
    \endverbatim

SourceFiles
    demCoupling.C

\*---------------------------------------------------------------------------*/

#ifndef demCoupling_H
#define demCoupling_H

#include "fvCFD.H"
#include "rust_dem.h"

#include <string>
#include <thread>

namespace Foam
{

/*---------------------------------------------------------------------------*\
                         Class demCoupling Declaration
\*---------------------------------------------------------------------------*/

class demCoupling
{
    // Private data

        //- The function table of the loaded DEM library
        struct library
        {
            void* handle = nullptr;
            decltype(&rdem_abi_version) abi_version = nullptr;
            decltype(&rdem_last_error) last_error = nullptr;
            decltype(&rdem_world_create_from_settings)
                world_create_from_settings = nullptr;
            decltype(&rdem_world_destroy) world_destroy = nullptr;
            decltype(&rdem_world_set_mesh) world_set_mesh = nullptr;
            decltype(&rdem_world_set_decomposition) world_set_decomposition = nullptr;
            decltype(&rdem_world_decompose) world_decompose = nullptr;
            decltype(&rdem_world_needs_curl) world_needs_curl = nullptr;
            decltype(&rdem_world_set_time) world_set_time = nullptr;
            decltype(&rdem_world_evolve) world_evolve = nullptr;
            decltype(&rdem_world_exchange) world_exchange = nullptr;
            decltype(&rdem_world_write) world_write = nullptr;
            decltype(&rdem_world_read) world_read = nullptr;
            decltype(&rdem_world_stats) world_stats = nullptr;
            decltype(&rdem_world_monitor) world_monitor = nullptr;
            decltype(&rdem_set_log_callback) set_log_callback = nullptr;
        };

        const fvMesh& mesh_;

        //- constant/demProperties
        IOdictionary properties_;

        //- Its 'coupling' sub-dictionary
        dictionary couplingDict_;

        library lib_;

        RdemWorld* world_;

        //- Fluid volume fraction alpha [-]
        volScalarField voidfraction_;

        //- Implicit momentum exchange coefficient [kg/m^3/s]
        volScalarField Ksl_;

        //- Drag-weighted particle velocity average [m/s]
        volVectorField Us_;

        //- Explicit force on the particles per volume [N/m^3]
        volVectorField fExplicit_;

        //- Include d(alpha)/dt in continuity
        bool ddtVoidfraction_;

        //- Time constant of the void fraction's time filter [s] (0: none)
        scalar alphaTime_;

        //- Laminar switch settings (ReCrit_ <= 0: off)
        scalar ReCrit_;
        word bulkPatch_;
        scalar bulkDiameter_;

        //- Bulk Reynolds number of the last step
        scalar Re_;

        //- Wall time spent in the DEM calls [s]
        scalar demTime_;

        //- The fluid's largest Courant number before this step (the fluid
        //  the particles move in), and whether its warning was printed
        scalar courant_;
        mutable bool courantWarned_;

        //- coupling/concurrentDem: the DEM of a step runs on its own thread
        //  while the fluid solves that step with the DEM's fields of the
        //  step before (one CFD step of lag)
        bool concurrent_;

        //- With concurrentDem: the DEM's fields for the coming step, written
        //  at write times so that a restart continues exactly
        autoPtr<volScalarField> voidfractionNext_;
        autoPtr<volScalarField> KslNext_;
        autoPtr<volVectorField> UsNext_;
        autoPtr<volVectorField> fExplicitNext_;

        //- With concurrentDem: the DEM step in flight, the fluid it moves
        //  in (copies: the fluid solve changes U meanwhile) and its outcome
        std::thread worker_;
        vectorField uBuf_;
        vectorField gradpBuf_;
        vectorField curlBuf_;
        RdemFluid asyncFluid_;
        scalar asyncDt_;
        scalar asyncTime_;
        RdemStatus asyncStatus_;
        const char* asyncCall_;
        std::string asyncError_;
        double asyncSeconds_;

        //- With concurrentDem: wall time the fluid waited for the DEM [s]
        scalar waitTime_;

        //- A decomposed run (mpirun ... -parallel): the fluid is decomposed;
        //  the DEM works on the undecomposed mesh, in the fluid fields
        //  gathered in its cell order
        bool parallel_;

        //- Parallel, coupling/parallelDem decomposed (the default): the DEM
        //  decomposed with the mesh, each rank stepping the particles in its
        //  cells (rust-dem/src/parallel); master: the DEM whole on the
        //  master, its fields scattered back
        bool decomposedDem_;

        //- Parallel, master: the undecomposed case's time and mesh
        autoPtr<Time> globalTime_;
        autoPtr<fvMesh> globalMesh_;

        //- Parallel: the number of cells of the undecomposed mesh
        label globalCells_;

        //- Parallel, where the DEM lives: for each processor, the global
        //  cell of each of its cells (its cellProcAddressing)
        List<labelList> procCells_;

        //- Whether the DEM needs curl(U) (lift on), known on every rank
        bool needsCurl_;


    // Private Member Functions

        void loadLibrary();
        void check(RdemStatus status, const char* call) const;

        //- The fluid's Courant number as the cause of a DEM failure, when
        //  it is above 5 (empty otherwise)
        std::string courantCause() const;
        void sendMesh();

        //- How the void fraction takes the DEM's
        enum class alphaUpdate { replace, filter, keep };

        //- Copy the DEM's coupling fields into voidfraction, Ksl, Us, fExplicit
        void fetchExchange(alphaUpdate update);

        //- The DEM's coupling fields of its mesh into these (as many cells)
        void worldExchange
        (
            scalarField& alpha,
            scalarField& Ksl,
            vectorField& Us,
            vectorField& fExplicit
        ) const;

        //- The same into the given fields (the void fraction filtered
        //  from voidfraction's current value)
        void fetchExchangeInto
        (
            alphaUpdate update,
            volScalarField& alpha,
            volScalarField& Ksl,
            volVectorField& Us,
            volVectorField& fExplicit
        );

        //- With concurrentDem: the fields for the coming step, read from
        //  the start time (a concurrent run wrote them) or else the ones
        //  the run starts with
        void createNextFields
        (
            const scalarField& KslRead,
            const vectorField& UsRead,
            const vectorField& fExplicitRead
        );

        //- Whether the DEM lives on this rank (serial, the master, or
        //  every rank of a decomposed DEM)
        bool demHere() const
        {
            return !parallel_ || decomposedDem_ || Pstream::master();
        }

        //- Parallel: read every processor's cellProcAddressing and the
        //  undecomposed mesh (master)
        void setUpParallel();

        //- Parallel: a cell field gathered on the master in the global
        //  cell order (serial: the field itself)
        template<class Type>
        Field<Type> gatherCells(const Field<Type>& local) const;

        //- Parallel: the inverse, from the master's global field
        template<class Type>
        void scatterCells(const Field<Type>& global, Field<Type>& local) const;

        //- Parallel, not the master: sleep until the master sends (its DEM
        //  step is done)
        void waitForMaster() const;

        //- The fluid the DEM is handed (curlU empty: none)
        RdemFluid fluidFields
        (
            const vectorField& U,
            const vectorField& gradp,
            const vectorField& curlU,
            const scalar rho,
            const scalar nu
        ) const;

        //- One DEM step of dt in the fluid f, its time set to t after;
        //  call: the library function that failed, if any
        RdemStatus advance
        (
            const RdemFluid& f,
            const scalar dt,
            const scalar t,
            const char*& call
        );

        //- The DEM line of the log, after a step (alpha: the DEM's void
        //  fraction of that step)
        void printStep(const volScalarField& alpha) const;

        //- With concurrentDem: the fluid of this step takes the DEM's
        //  fields of the step before, and the particles' step starts on
        //  its own thread in copies of the current fluid fields
        void launch
        (
            const volVectorField& U,
            const volVectorField& gradp,
            const dimensionedScalar& rho,
            const volScalarField& nu,
            const tmp<volVectorField>& tcurlU
        );
        fileName demDir(const word& timeName) const;

        //- Stop when the start time has no DEM state but a coupled run
        //  wrote particles there (unless demProperties says startEmpty)
        void refuseMissingState(const fileName& restartDir) const;


public:

    // Constructors

        //- Load the DEM, hand it the mesh, restart it if the start time has
        //  a DEM state
        demCoupling(const fvMesh& mesh);

        //- No copy
        demCoupling(const demCoupling&) = delete;
        void operator=(const demCoupling&) = delete;


    //- Destructor
    ~demCoupling();


    // Member Functions

        //- Advance the particles over the coming time step in the fluid
        //  (U, grad(p)) and update voidfraction, Ksl, Us and fExplicit;
        //  courant: the fluid's largest Courant number (CoNum), named as
        //  the cause when the DEM fails in an unresolved fluid.
        //  With concurrentDem: set voidfraction, Ksl, Us and fExplicit to
        //  the DEM's fields of the step before, start the particles' step
        //  on its own thread and return; finish() completes it.
        void evolve
        (
            const volVectorField& U,
            const volVectorField& gradp,
            const dimensionedScalar& rho,
            const volScalarField& nu,
            const scalar courant
        );

        //- Scale the turbulent viscosity nut to zero below the critical
        //  bulk Reynolds number (physics.md section 1); nutPtr: the
        //  turbulence model's nut (null for a laminar model)
        void laminarSwitch
        (
            const surfaceScalarField& alphaPhi,
            const volScalarField& nu,
            volScalarField* nutPtr
        );

        //- With concurrentDem: wait for the DEM step that evolve() started
        //  and keep its fields for the coming step (nothing otherwise).
        //  Call after the fluid solve, before the monitor and the writes.
        void finish();

        //- Write the DEM state at OpenFOAM's write times
        void write() const;

        //- Hand the plug monitor of the DEM the fluid figures of this step
        //  (plugMonitor measures them)
        RdemMonitorReport monitor(const RdemFlowSample& sample);

        //- Figures of the last DEM step
        RdemStats stats() const;

        //- The settings file, constant/demProperties
        const IOdictionary& properties() const { return properties_; }

        //- Access
        volScalarField& voidfraction() { return voidfraction_; }
        const volScalarField& Ksl() const { return Ksl_; }
        const volVectorField& Us() const { return Us_; }
        const volVectorField& fExplicit() const { return fExplicit_; }
        bool ddtVoidfraction() const { return ddtVoidfraction_; }
};


} // End namespace Foam

#endif

// ************************************************************************* //
