/*---------------------------------------------------------------------------*\
    demPimpleFoam: CFD-DEM coupling of OpenFOAM v1912 with the rust-dem library.
    License: GPL-3.0-or-later (as OpenFOAM).
\*---------------------------------------------------------------------------*/

#include "demCoupling.H"
#include "labelIOList.H"

#include <mpi.h>
#include "dictToJson.H"
#include "uniformDimensionedFields.H"
#include "fvc.H"
#include "zeroGradientFvPatchFields.H"
#include "OSspecific.H"

#include <dlfcn.h>
#include <fenv.h>
#include <unistd.h>
#include <climits>
#include <cstdlib>
#include <vector>
#include <chrono>
#include <atomic>
#include <chrono>
#include <iomanip>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

// * * * * * * * * * * * * * Private Member Functions  * * * * * * * * * * * //

namespace
{

//- The fluid's Courant number above which the solver warns once and a DEM
//  failure names it as the likely cause. A PIMPLE step with one outer
//  corrector is not resolved in time above about 1; the orifice tutorial
//  reaches 1.4 in the jet, so the word is kept for steps well past that.
constexpr double warnCourant = 5;

//- A number to 4 significant digits, for messages
std::string sig4(const double x)
{
    std::ostringstream os;
    os << std::setprecision(4) << x;
    return os.str();
}

//- Directory of the running executable (for <bin>/../lib/librust_dem.so)
Foam::fileName executableDir()
{
    char buf[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0)
    {
        return Foam::fileName(".");
    }
    buf[n] = '\0';
    return Foam::fileName(buf).path();
}

//- The DEM library's messages, printed as OpenFOAM prints its own:
//  warnings through Warning, notes through Info.
void printDemMessage(const int32_t level, const std::string& message)
{
    if (Foam::Pstream::parRun() && !Foam::Pstream::master())
    {
        // A rank of a decomposed DEM: its warnings (about its particles)
        // with the rank's prefix; its notes are the master's too
        if (level == 1)
        {
            Foam::Pout<< "rust-dem: warning: " << message.c_str() << Foam::endl;
        }
        return;
    }
    if (level == 1)
    {
        Foam::Warning<< "rust-dem: " << message.c_str() << Foam::endl;
    }
    else
    {
        Foam::Info<< "rust-dem: " << message.c_str() << Foam::endl;
    }
}

//- While a DEM step runs on its own thread (concurrentDem), its messages
//  wait here: OpenFOAM's streams belong to the fluid's thread. The fluid
//  prints them when the step is done (flushDemMessages).
std::atomic<bool> deferDemMessages(false);
std::mutex deferredMutex;
std::vector<std::pair<int32_t, std::string>> deferredMessages;

//- The library calls this one message at a time, from the thread of the
//  DEM call.
extern "C" void demLogMessage(int32_t level, const char* message, void*)
{
    if (deferDemMessages.load())
    {
        std::lock_guard<std::mutex> lock(deferredMutex);
        deferredMessages.emplace_back(level, message);
        return;
    }
    printDemMessage(level, message);
}

void flushDemMessages()
{
    std::vector<std::pair<int32_t, std::string>> messages;
    {
        std::lock_guard<std::mutex> lock(deferredMutex);
        messages.swap(deferredMessages);
    }
    for (const auto& m : messages)
    {
        printDemMessage(m.first, m.second);
    }
}


//- Floating-point traps off while the DEM computes. OpenFOAM traps
//  invalid operations (FOAM_SIGFPE) and would kill the run inside the
//  library; rust-dem checks its own results and names the particle whose
//  state is not finite, which is the message a user needs.
class fpeGuard
{
    int saved_;

public:

    fpeGuard()
    :
        saved_(::fegetexcept())
    {
        ::fedisableexcept(FE_ALL_EXCEPT);
    }

    ~fpeGuard()
    {
        ::feclearexcept(FE_ALL_EXCEPT);
        ::feenableexcept(saved_);
    }
};

} // End anonymous namespace


void Foam::demCoupling::loadLibrary()
{
    fileName libPath;
    const char* env = ::getenv("RUST_DEM_LIBRARY");
    if (couplingDict_.found("library"))
    {
        libPath = couplingDict_.get<fileName>("library");
        libPath.expand();
    }
    else if (env && *env)
    {
        libPath = env;
    }
    else
    {
        libPath = executableDir()/".."/"lib"/"librust_dem.so";
    }

    lib_.handle = ::dlopen(libPath.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib_.handle)
    {
        FatalErrorInFunction
            << "Cannot load the DEM library " << libPath << nl
            << "    " << ::dlerror() << nl
            << "    Build it with ./Allwmake at the top of the repository, or"
            << " point to it with the keyword 'library' in the 'coupling'"
            << " dictionary of " << properties_.objectPath()
            << " or the environment variable RUST_DEM_LIBRARY." << nl
            << exit(FatalError);
    }

    auto sym = [&](const char* name) -> void*
    {
        void* p = ::dlsym(lib_.handle, name);
        if (!p)
        {
            FatalErrorInFunction
                << "The DEM library " << libPath << " has no symbol '" << name
                << "': it is older or newer than this solver. Rebuild both"
                << " with ./Allwmake." << nl
                << exit(FatalError);
        }
        return p;
    };

    #define LOAD(member, name)                                                \
        lib_.member = reinterpret_cast<decltype(lib_.member)>(sym(#name))

    LOAD(abi_version, rdem_abi_version);
    LOAD(last_error, rdem_last_error);
    LOAD(world_create_from_settings, rdem_world_create_from_settings);
    LOAD(world_destroy, rdem_world_destroy);
    LOAD(world_set_mesh, rdem_world_set_mesh);
    LOAD(world_set_decomposition, rdem_world_set_decomposition);
    LOAD(world_decompose, rdem_world_decompose);
    LOAD(world_needs_curl, rdem_world_needs_curl);
    LOAD(world_set_time, rdem_world_set_time);
    LOAD(world_evolve, rdem_world_evolve);
    LOAD(world_exchange, rdem_world_exchange);
    LOAD(world_write, rdem_world_write);
    LOAD(world_read, rdem_world_read);
    LOAD(world_stats, rdem_world_stats);
    LOAD(world_monitor, rdem_world_monitor);
    LOAD(set_log_callback, rdem_set_log_callback);

    #undef LOAD

    if (lib_.abi_version() != RDEM_ABI_VERSION)
    {
        FatalErrorInFunction
            << "The DEM library " << libPath << " implements C ABI version "
            << lib_.abi_version() << " but this solver was built for version "
            << RDEM_ABI_VERSION << ". Rebuild both with ./Allwmake." << nl
            << exit(FatalError);
    }

    Info<< "DEM library: " << libPath << " (C ABI " << RDEM_ABI_VERSION
        << ")" << endl;

    check(lib_.set_log_callback(&demLogMessage, nullptr), "rdem_set_log_callback");
}


std::string Foam::demCoupling::courantCause() const
{
    if (courant_ <= warnCourant)
    {
        return std::string();
    }
    std::ostringstream os;
    os  << "    The fluid's Courant number was " << sig4(courant_)
        << " before this step (deltaT " << sig4(mesh_.time().deltaTValue())
        << " s in system/controlDict): the fluid is not resolved in time, "
        << "and its velocity is what moves the particles. This, rather than "
        << "the contact settings, is the likely cause: lower deltaT to about "
        << sig4(0.5*mesh_.time().deltaTValue()/courant_)
        << " s (Courant number 0.5), or set adjustTimeStep yes and maxCo 0.5."
        << '\n';
    return os.str();
}


void Foam::demCoupling::check(RdemStatus status, const char* call) const
{
    if (status != RdemOk)
    {
        FatalErrorInFunction
            << "DEM (rust-dem) " << call << " failed:" << nl
            << "    " << lib_.last_error() << nl
            << courantCause().c_str()
            << exit(FatalError);
    }
}


void Foam::demCoupling::setUpParallel()
{
    // Each processor's cells in the undecomposed mesh: decomposePar's
    // constant/polyMesh/cellProcAddressing of the processor folder
    const labelIOList addressing
    (
        IOobject
        (
            "cellProcAddressing",
            mesh_.facesInstance(),
            polyMesh::meshSubDir,
            mesh_,
            IOobject::READ_IF_PRESENT,
            IOobject::NO_WRITE,
            false
        )
    );
    if (addressing.size() != mesh_.nCells())
    {
        FatalErrorInFunction
            << "A decomposed run needs constant/polyMesh/cellProcAddressing"
            << " in every processor folder (decomposePar writes it): "
            << addressing.objectPath() << " has " << addressing.size()
            << " entries for " << mesh_.nCells() << " cells. Decompose the"
            << " case with decomposePar." << nl << exit(FatalError);
    }
    procCells_.setSize(Pstream::nProcs());
    procCells_[Pstream::myProcNo()] = addressing;
    Pstream::gatherList(procCells_);
    if (decomposedDem_)
    {
        // Every rank's DEM needs the whole map
        Pstream::scatterList(procCells_);
    }

    if (Pstream::master())
    {
        // The undecomposed mesh (the case's constant/polyMesh, which
        // decomposePar leaves in place), read as a serial run would
        const bool parRun = Pstream::parRun();
        Pstream::parRun() = false;
        globalTime_ = Time::New(mesh_.time().globalPath());
        globalMesh_.reset
        (
            new fvMesh
            (
                IOobject
                (
                    fvMesh::defaultRegion,
                    globalTime_->timeName(),
                    globalTime_(),
                    IOobject::MUST_READ
                )
            )
        );
        // The geometry the DEM gets, computed now, in serial
        globalMesh_->C();
        globalMesh_->V();
        Pstream::parRun() = parRun;

        label n = 0;
        forAll(procCells_, proci)
        {
            n += procCells_[proci].size();
            for (const label celli : procCells_[proci])
            {
                if (celli < 0 || celli >= globalMesh_->nCells())
                {
                    FatalErrorInFunction
                        << "processor" << proci << "'s cellProcAddressing"
                        << " names cell " << celli << ", but the case's"
                        << " constant/polyMesh has " << globalMesh_->nCells()
                        << " cells: decompose the case again (decomposePar"
                        << " -force)" << nl << exit(FatalError);
                }
            }
        }
        if (n != globalMesh_->nCells())
        {
            FatalErrorInFunction
                << "the processors hold " << n << " cells, the case's"
                << " constant/polyMesh " << globalMesh_->nCells()
                << ": decompose the case again (decomposePar -force)" << nl
                << exit(FatalError);
        }
        Info<< "DEM: decomposed run on " << Pstream::nProcs()
            << " processors: the fluid decomposed, "
            << (
                   decomposedDem_
                 ? "the DEM decomposed with it (each rank the particles in"
                   " its cells, on the undecomposed mesh of "
                 : "the DEM whole on the master (parallelDem master; "
               )
            << globalMesh_->nCells() << " cells)" << endl;
        globalCells_ = globalMesh_->nCells();
    }
    Pstream::scatter(globalCells_);
}


template<class Type>
Foam::Field<Type> Foam::demCoupling::gatherCells(const Field<Type>& local) const
{
    if (!parallel_)
    {
        return local;
    }
    List<Field<Type>> parts(Pstream::nProcs());
    parts[Pstream::myProcNo()] = local;
    Pstream::gatherList(parts);
    if (decomposedDem_)
    {
        // On every rank: each steps its particles in the whole fluid
        Pstream::scatterList(parts);
    }
    Field<Type> global;
    if (demHere())
    {
        global.setSize(globalCells_);
        forAll(parts, proci)
        {
            const labelList& cells = procCells_[proci];
            forAll(cells, i)
            {
                global[cells[i]] = parts[proci][i];
            }
        }
    }
    return global;
}


template<class Type>
void Foam::demCoupling::scatterCells
(
    const Field<Type>& global,
    Field<Type>& local
) const
{
    if (!parallel_)
    {
        local = global;
        return;
    }
    // Each processor gets its own cells only (Pstream::scatterList would
    // send each the whole list)
    if (Pstream::master())
    {
        for (label proci = 1; proci < Pstream::nProcs(); ++proci)
        {
            OPstream toProc(Pstream::commsTypes::scheduled, proci);
            toProc << Field<Type>(global, procCells_[proci]);
        }
        local = Field<Type>(global, procCells_[Pstream::masterNo()]);
    }
    else
    {
        IPstream fromMaster(Pstream::commsTypes::scheduled, Pstream::masterNo());
        fromMaster >> local;
    }
}


void Foam::demCoupling::waitForMaster() const
{
    // While the master's DEM runs, the other ranks wait here, asleep:
    // a blocking receive would spin a core the DEM's threads could use.
    // OpenFOAM v1912's world communicator is MPI_COMM_WORLD.
    int arrived = 0;
    while (true)
    {
        MPI_Iprobe
        (
            Pstream::masterNo(), MPI_ANY_TAG, MPI_COMM_WORLD, &arrived,
            MPI_STATUS_IGNORE
        );
        if (arrived)
        {
            return;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
}


void Foam::demCoupling::sendMesh()
{
    // The DEM's mesh: the case's, undecomposed in a decomposed run, read
    // on the master (the other ranks cannot read the undecomposed case's
    // system files in serial); a decomposed DEM's other ranks get its
    // arrays from the master.
    pointField pts;
    labelList offsets, facePoints, owner, neighbour, patchStart, patchSize;
    wordList patchName, patchType;
    vectorField centres;
    scalarField volumes;
    label nInternal = 0;
    if (!parallel_ || Pstream::master())
    {
        const fvMesh& mesh = parallel_ ? globalMesh_() : mesh_;
        pts = mesh.points();
        const faceList& faces = mesh.faces();
        offsets.setSize(faces.size() + 1, 0);
        label n = 0;
        forAll(faces, facei)
        {
            n += faces[facei].size();
        }
        facePoints.setSize(n);
        n = 0;
        forAll(faces, facei)
        {
            for (const label pointi : faces[facei])
            {
                facePoints[n++] = pointi;
            }
            offsets[facei + 1] = n;
        }
        owner = mesh.faceOwner();
        neighbour = mesh.faceNeighbour();
        nInternal = mesh.nInternalFaces();
        const polyBoundaryMesh& bm = mesh.boundaryMesh();
        patchName = bm.names();
        patchType = bm.types();
        patchStart.setSize(bm.size());
        patchSize.setSize(bm.size());
        forAll(bm, patchi)
        {
            patchStart[patchi] = bm[patchi].start();
            patchSize[patchi] = bm[patchi].size();
        }
        centres = mesh.C().primitiveField();
        volumes = mesh.V().field();
    }
    if (decomposedDem_)
    {
        Pstream::scatter(pts);
        Pstream::scatter(offsets);
        Pstream::scatter(facePoints);
        Pstream::scatter(owner);
        Pstream::scatter(neighbour);
        Pstream::scatter(nInternal);
        Pstream::scatter(patchName);
        Pstream::scatter(patchType);
        Pstream::scatter(patchStart);
        Pstream::scatter(patchSize);
        Pstream::scatter(centres);
        Pstream::scatter(volumes);
    }

    std::vector<RdemPatch> patches(patchName.size());
    forAll(patchName, patchi)
    {
        patches[patchi].name = patchName[patchi].c_str();
        patches[patchi].patch_type = patchType[patchi].c_str();
        patches[patchi].start = patchStart[patchi];
        patches[patchi].size = patchSize[patchi];
    }

    static_assert(sizeof(label) == sizeof(int32_t), "32-bit labels");

    RdemMesh m;
    m.points = reinterpret_cast<const double*>(pts.cdata());
    m.n_points = pts.size();
    m.face_offsets = offsets.cdata();
    m.face_points = facePoints.cdata();
    m.n_faces = offsets.size() - 1;
    m.owner = owner.cdata();
    m.neighbour = neighbour.cdata();
    m.n_internal_faces = nInternal;
    m.cell_centres = reinterpret_cast<const double*>(centres.cdata());
    m.cell_volumes = volumes.cdata();
    m.n_cells = centres.size();

    check
    (
        lib_.world_set_mesh(world_, &m, patches.data(), patches.size()),
        "rdem_world_set_mesh"
    );
}


void Foam::demCoupling::fetchExchange(const alphaUpdate update)
{
    fetchExchangeInto(update, voidfraction_, Ksl_, Us_, fExplicit_);
}


void Foam::demCoupling::worldExchange
(
    scalarField& alpha,
    scalarField& Ksl,
    vectorField& Us,
    vectorField& fExplicit
) const
{
    fpeGuard guard;
    RdemExchange ex;
    ex.voidfraction = alpha.data();
    ex.ksl = Ksl.data();
    ex.us = reinterpret_cast<double*>(Us.data());
    ex.f_explicit = reinterpret_cast<double*>(fExplicit.data());
    ex.n_cells = alpha.size();
    check(lib_.world_exchange(world_, &ex), "rdem_world_exchange");
}


void Foam::demCoupling::fetchExchangeInto
(
    const alphaUpdate update,
    volScalarField& alphaField,
    volScalarField& KslField,
    volVectorField& UsField,
    volVectorField& fExplicitField
)
{
    scalarField alphaDem(mesh_.nCells());
    if (!parallel_)
    {
        worldExchange
        (
            alphaDem, KslField.primitiveFieldRef(), UsField.primitiveFieldRef(),
            fExplicitField.primitiveFieldRef()
        );
    }
    else if (decomposedDem_)
    {
        // Every rank's DEM holds the fields summed over the ranks, in the
        // global cell order: each takes its cells
        const label n = globalCells_;
        scalarField alphaG(n), KslG(n);
        vectorField UsG(n), fExplicitG(n);
        worldExchange(alphaG, KslG, UsG, fExplicitG);
        const labelList& mine = procCells_[Pstream::myProcNo()];
        alphaDem = scalarField(alphaG, mine);
        KslField.primitiveFieldRef() = scalarField(KslG, mine);
        UsField.primitiveFieldRef() = vectorField(UsG, mine);
        fExplicitField.primitiveFieldRef() = vectorField(fExplicitG, mine);
    }
    else
    {
        // The master's DEM fills the global fields; each processor takes
        // its cells
        const label n = Pstream::master() ? globalMesh_->nCells() : 0;
        scalarField alphaG(n), KslG(n);
        vectorField UsG(n), fExplicitG(n);
        if (Pstream::master())
        {
            worldExchange(alphaG, KslG, UsG, fExplicitG);
        }
        if (!Pstream::master())
        {
            waitForMaster();
        }
        scatterCells(alphaG, alphaDem);
        scatterCells(KslG, KslField.primitiveFieldRef());
        scatterCells(UsG, UsField.primitiveFieldRef());
        scatterCells(fExplicitG, fExplicitField.primitiveFieldRef());
    }

    scalarField& alpha = alphaField.primitiveFieldRef();
    if (&alphaField != &voidfraction_ && update != alphaUpdate::keep)
    {
        // The step's field filtered from the one the fluid uses now
        alpha = voidfraction_.primitiveField();
    }
    if (update == alphaUpdate::filter && alphaTime_ > 0)
    {
        // Exponential time filter of the void fraction over alphaTime_:
        // the field is a coarse-grained average in time as well as in
        // space, so that particles jostling in a packed deposit, or a
        // satellite point crossing a face, do not jolt d(alpha)/dt and the
        // pressure. Particle volume is conserved over time: the field
        // relaxes towards the DEM's with weight dt/(T + dt) per step.
        const scalar dt = mesh_.time().deltaTValue();
        alpha += (dt/(alphaTime_ + dt))*(alphaDem - alpha);
    }
    else if (update != alphaUpdate::keep)
    {
        alpha = alphaDem;
    }

    alphaField.correctBoundaryConditions();
    KslField.correctBoundaryConditions();
    UsField.correctBoundaryConditions();
    fExplicitField.correctBoundaryConditions();
}


void Foam::demCoupling::createNextFields
(
    const scalarField& KslRead,
    const vectorField& UsRead,
    const vectorField& fExplicitRead
)
{
    const word t = mesh_.time().timeName();
    auto io = [&](const word& name)
    {
        return IOobject
        (
            name, t, mesh_, IOobject::READ_IF_PRESENT, IOobject::AUTO_WRITE
        );
    };
    auto written = [&](const word& name, const bool vector)
    {
        IOobject field(name, t, mesh_, IOobject::MUST_READ);
        return
            vector
          ? field.typeHeaderOk<volVectorField>(true)
          : field.typeHeaderOk<volScalarField>(true);
    };
    const bool restart =
        written("voidfractionNext", false) && written("KslNext", false)
     && written("UsNext", true) && written("fExplicitNext", true);

    // Read when all four are there (a concurrent run wrote them); else the
    // fields this run starts with: the void fraction as set above and the
    // exchange fields as read (what the DEM's last step gave the fluid)
    voidfractionNext_.reset(new volScalarField(io("voidfractionNext"), voidfraction_));
    KslNext_.reset(new volScalarField(io("KslNext"), Ksl_));
    UsNext_.reset(new volVectorField(io("UsNext"), Us_));
    fExplicitNext_.reset(new volVectorField(io("fExplicitNext"), fExplicit_));
    if (restart)
    {
        // The copy constructor with READ_IF_PRESENT does not read: read here
        voidfractionNext_.reset(new volScalarField(io("voidfractionNext"), mesh_));
        KslNext_.reset(new volScalarField(io("KslNext"), mesh_));
        UsNext_.reset(new volVectorField(io("UsNext"), mesh_));
        fExplicitNext_.reset(new volVectorField(io("fExplicitNext"), mesh_));
        Info<< "DEM: concurrentDem: the fields for the coming step read from "
            << t << "/{voidfraction,Ksl,Us,fExplicit}Next" << endl;
    }
    else
    {
        KslNext_->primitiveFieldRef() = KslRead;
        UsNext_->primitiveFieldRef() = UsRead;
        fExplicitNext_->primitiveFieldRef() = fExplicitRead;
        KslNext_->correctBoundaryConditions();
        UsNext_->correctBoundaryConditions();
        fExplicitNext_->correctBoundaryConditions();
    }
}


Foam::fileName Foam::demCoupling::demDir(const word& timeName) const
{
    // A decomposed run's DEM state lives in the undecomposed case
    return
        (parallel_ ? mesh_.time().globalPath() : mesh_.time().path())
       /timeName/"dem";
}


void Foam::demCoupling::refuseMissingState(const fileName& restartDir) const
{
    // A time a coupled run wrote has dem/state.json; without it (a write
    // killed half-way, a file deleted) the DEM would start empty and every
    // particle of the run would be lost without a word.
    const fileName timeDir = restartDir.path();
    // A time demPimpleFoam wrote: its DEM output, or its fields (the
    // solver writes them first; voidfraction beside uniform/time) without it.
    auto written = [](const fileName& dir)
    {
        return
            exists(dir/"dem") || isDir(dir/"lagrangian")
         || (isFile(dir/"uniform"/"time") && isFile(dir/"voidfraction"));
    };
    // A decomposed run writes its fields in the processor folders
    const bool wrote =
        written(timeDir)
     || (parallel_ && written(mesh_.time().path()/timeDir.name()));
    if (!wrote || properties_.getOrDefault<Switch>("startEmpty", false))
    {
        return;
    }
    std::string evidence;
    if (exists(restartDir))
    {
        evidence = "the folder " + restartDir + " (without a state.json file)";
    }
    if (isDir(timeDir/"lagrangian"))
    {
        evidence +=
            (evidence.empty() ? "" : " and ")
          + std::string("the particle cloud in ") + timeDir/"lagrangian";
    }
    if (evidence.empty())
    {
        evidence = "the fields demPimpleFoam wrote there (" + timeDir/"voidfraction" + ")";
    }
    // The latest earlier time a run can start from: one with a complete DEM
    // state, or one no coupled run wrote (the DEM starts as at the start).
    std::string earlier = "none";
    for (const instant& t : Time::findTimes(mesh_.time().path()))
    {
        const fileName dir = mesh_.time().path()/t.name();
        if
        (
            t.value() < mesh_.time().value()
         && (isFile(dir/"dem"/"state.json") || !written(dir))
        )
        {
            earlier = "the latest is " + t.name();
        }
    }
    FatalErrorInFunction
        << "the start time " << mesh_.time().timeName().c_str()
        << " has no DEM state: " << (restartDir/"state.json").c_str()
        << " is missing, but " << evidence.c_str()
        << (evidence.find(" and ") == std::string::npos ? " shows" : " show")
        << " that particles were written at this time;"
        << " starting the DEM empty would lose them." << nl
        << "    Either restart from an earlier complete time ("
        << earlier.c_str()
        << ": set startFrom startTime and startTime in system/controlDict,"
        << " or remove the incomplete time folder " << timeDir.c_str() << ")," << nl
        << "    or, to start the DEM empty at this time on purpose, set"
        << " 'startEmpty yes;' in " << properties_.objectPath().c_str() << "." << nl
        << exit(FatalError);
}


// * * * * * * * * * * * * * * * * Constructors  * * * * * * * * * * * * * * //

Foam::demCoupling::demCoupling(const fvMesh& mesh)
:
    mesh_(mesh),
    properties_
    (
        IOobject
        (
            "demProperties",
            mesh.time().constant(),
            mesh,
            IOobject::MUST_READ,
            IOobject::NO_WRITE
        )
    ),
    couplingDict_(properties_.subOrEmptyDict("coupling")),
    world_(nullptr),
    voidfraction_
    (
        IOobject
        (
            "voidfraction",
            mesh.time().timeName(),
            mesh,
            IOobject::READ_IF_PRESENT,
            IOobject::AUTO_WRITE
        ),
        mesh,
        dimensionedScalar("one", dimless, 1.0),
        zeroGradientFvPatchScalarField::typeName
    ),
    Ksl_
    (
        IOobject
        (
            "Ksl",
            mesh.time().timeName(),
            mesh,
            IOobject::READ_IF_PRESENT,
            IOobject::AUTO_WRITE
        ),
        mesh,
        dimensionedScalar("zero", dimDensity/dimTime, 0.0),
        zeroGradientFvPatchScalarField::typeName
    ),
    Us_
    (
        IOobject
        (
            "Us",
            mesh.time().timeName(),
            mesh,
            IOobject::READ_IF_PRESENT,
            IOobject::AUTO_WRITE
        ),
        mesh,
        dimensionedVector("zero", dimVelocity, Zero),
        zeroGradientFvPatchVectorField::typeName
    ),
    fExplicit_
    (
        IOobject
        (
            "fExplicit",
            mesh.time().timeName(),
            mesh,
            IOobject::READ_IF_PRESENT,
            IOobject::AUTO_WRITE
        ),
        mesh,
        dimensionedVector("zero", dimForce/dimVolume, Zero),
        zeroGradientFvPatchVectorField::typeName
    ),
    ddtVoidfraction_(true),
    alphaTime_(0),
    ReCrit_(-1),
    bulkPatch_(),
    bulkDiameter_(0),
    Re_(0),
    demTime_(0),
    courant_(0),
    courantWarned_(false),
    concurrent_(false),
    asyncDt_(0),
    asyncTime_(0),
    asyncStatus_(RdemOk),
    asyncCall_(""),
    asyncSeconds_(0),
    waitTime_(0),
    parallel_(Pstream::parRun()),
    decomposedDem_(false),
    globalCells_(0),
    needsCurl_(false)
{
    if (parallel_)
    {
        const word where =
            couplingDict_.getOrDefault<word>("parallelDem", "decomposed");
        if (where != "decomposed" && where != "master")
        {
            FatalIOErrorInFunction(couplingDict_)
                << "parallelDem '" << where << "': allowed values are"
                << " decomposed (the DEM decomposed with the mesh, the"
                << " default) and master (the DEM whole on the master)" << nl
                << exit(FatalIOError);
        }
        decomposedDem_ = (where == "decomposed");
    }
    // mpirun -np N without -parallel starts N serial runs of the same case,
    // which would write the same files at once
    if (!parallel_)
    {
        for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
        {
            const char* n = ::getenv(var);
            if (n && ::atoi(n) > 1)
            {
                FatalErrorInFunction
                    << "started by mpirun as one of " << n << " processes"
                    << " without -parallel: each would run the whole case"
                    << " and write the same files. Decompose the case"
                    << " (decomposePar) and run mpirun -np " << n
                    << " demPimpleFoam -parallel, or run one process." << nl
                    << exit(FatalError);
            }
        }
    }

    if (demHere())
    {
        loadLibrary();
    }

    // The DEM checks the whole of demProperties first (the coupling
    // dictionary's keywords too), with the messages of 'rust-dem check'
    {
        // Read on every rank: in a decomposed run the master reads it and
        // sends it to the others
        const uniformDimensionedVectorField g
        (
            IOobject
            (
                "g",
                mesh.time().constant(),
                mesh,
                IOobject::MUST_READ,
                IOobject::NO_WRITE,
                false
            )
        );
        if (demHere())
        {
            const std::string settings =
                dictToJson(properties_.filePath())(properties_);
            check
            (
                lib_.world_create_from_settings
                (
                    (
                        parallel_ ? mesh.time().globalPath() : mesh.time().path()
                    ).c_str(),
                    settings.c_str(),
                    reinterpret_cast<const double*>(g.value().cdata()),
                    &world_
                ),
                "rdem_world_create_from_settings"
            );
        }
    }

    ddtVoidfraction_ =
        couplingDict_.getOrDefault<Switch>("ddtVoidfraction", true);
    concurrent_ = couplingDict_.getOrDefault<Switch>("concurrentDem", false);
    if (concurrent_ && parallel_)
    {
        FatalIOErrorInFunction(couplingDict_)
            << "concurrentDem on is not available in a decomposed run yet:"
            << " set concurrentDem off, or run without -parallel" << nl
            << exit(FatalIOError);
    }
    alphaTime_ =
        couplingDict_.getOrDefault<scalar>("voidFractionTimeAveraging", 0);
    if (alphaTime_ < 0)
    {
        FatalIOErrorInFunction(couplingDict_)
            << "voidFractionTimeAveraging " << alphaTime_ << " must be 0 (off)"
            << " or a positive time constant in seconds" << nl
            << exit(FatalIOError);
    }
    if (couplingDict_.found("laminarSwitch"))
    {
        const dictionary& ls = couplingDict_.subDict("laminarSwitch");
        ReCrit_ = ls.get<scalar>("Re");
        bulkPatch_ = ls.get<word>("patch");
        bulkDiameter_ = ls.get<scalar>("diameter");
        if (mesh_.boundaryMesh().findPatchID(bulkPatch_) < 0)
        {
            // The wording of 'rust-dem check'
            std::string names;
            for (const word& name : mesh_.boundaryMesh().names())
            {
                names += (names.empty() ? "" : ", ") + name;
            }
            FatalIOErrorInFunction(ls)
                << "laminarSwitch: patch '" << bulkPatch_
                << "' is not in the mesh; the mesh has patches " << names
                << nl << exit(FatalIOError);
        }
        if (bulkDiameter_ <= 0)
        {
            FatalIOErrorInFunction(ls)
                << "laminarSwitch: diameter must be positive" << nl
                << exit(FatalIOError);
        }
    }

    if (parallel_)
    {
        setUpParallel();
    }
    if (demHere())
    {
        sendMesh();
        needsCurl_ = lib_.world_needs_curl(world_) != 0;
    }
    if (decomposedDem_)
    {
        // Each rank owns the particles in its cells
        const label n = globalCells_;
        std::vector<int32_t> proc(n, -1);
        forAll(procCells_, proci)
        {
            for (const label celli : procCells_[proci])
            {
                proc[celli] = proci;
            }
        }
        check
        (
            lib_.world_decompose(world_, Pstream::nProcs(), proc.data(), n),
            "rdem_world_decompose"
        );
    }
    if (parallel_ && Pstream::master())
    {
        // The cloud is written per processor too (reconstructPar, ParaView's
        // decomposed case)
        const label n = globalMesh_->nCells();
        std::vector<int32_t> proc(n, -1), local(n, -1);
        forAll(procCells_, proci)
        {
            forAll(procCells_[proci], i)
            {
                proc[procCells_[proci][i]] = proci;
                local[procCells_[proci][i]] = i;
            }
        }
        check
        (
            lib_.world_set_decomposition
            (
                world_, Pstream::nProcs(), proc.data(), local.data(), n
            ),
            "rdem_world_set_decomposition"
        );
    }
    Pstream::scatter(needsCurl_);

    // An injection that cannot start before the run ends: no particle would
    // enter, and nothing else would say why.
    if (properties_.isDict("injection"))
    {
        const scalar tInj =
            properties_.subDict("injection").getOrDefault<scalar>("startTime", 0);
        const scalar tEnd = mesh.time().endTime().value();
        if (tInj >= tEnd)
        {
            WarningInFunction
                << "injection startTime " << tInj << " s in "
                << properties_.objectPath().c_str()
                << " is not before endTime " << tEnd
                << " s in system/controlDict: no particle will be injected in"
                << " this run" << endl;
        }
    }

    if (demHere())
    {
        const fileName restartDir = demDir(mesh.time().timeName());
        if (isFile(restartDir/"state.json"))
        {
            Info<< "DEM: restarting from " << restartDir << endl;
            check(lib_.world_read(world_, restartDir.c_str()), "rdem_world_read");
        }
        else
        {
            refuseMissingState(restartDir);
        }
        check
        (
            lib_.world_set_time(world_, mesh.time().value()),
            "rdem_world_set_time"
        );
    }

    // Start from the void fraction of the particles present now (initial
    // particles or a restart), so that d(alpha)/dt has no jump at the first
    // step; a time-filtered field continues from the one written.
    const bool alphaWritten =
        IOobject
        (
            "voidfraction",
            mesh.time().timeName(),
            mesh,
            IOobject::MUST_READ
        ).typeHeaderOk<volScalarField>(true);
    // The exchange fields as read: with concurrentDem, the first step's
    // fluid takes them when the start time has no fields for the coming step
    const scalarField KslRead(Ksl_.primitiveField());
    const vectorField UsRead(Us_.primitiveField());
    const vectorField fExplicitRead(fExplicit_.primitiveField());
    fetchExchange
    (
        alphaTime_ > 0 && alphaWritten
      ? alphaUpdate::keep
      : alphaUpdate::replace
    );
    if (concurrent_)
    {
        createNextFields(KslRead, UsRead, fExplicitRead);
    }

    const RdemStats s = stats();
    Info<< "DEM: " << s.n_particles << " particles, DEM step "
        << s.dem_dt << " s, ddt(voidfraction) "
        << (ddtVoidfraction_ ? "on" : "off") << ", laminar switch "
        << (ReCrit_ > 0 ? "below Re " + Foam::name(ReCrit_) : word("off"))
        << (
               concurrent_
             ? ", concurrentDem on (the DEM of a step runs while the fluid"
               " solves it with the particles of the step before)"
             : ""
           )
        << nl << endl;
}


// * * * * * * * * * * * * * * * * Destructor  * * * * * * * * * * * * * * * //

Foam::demCoupling::~demCoupling()
{
    if (worker_.joinable())
    {
        // A run that stops between evolve() and finish() (a fatal error in
        // the fluid): the step in flight must end before the world goes
        worker_.join();
        deferDemMessages = false;
        flushDemMessages();
    }
    if (world_ && lib_.world_stats && demHere())
    {
        // Where the time went: fluid (everything but the DEM calls) and DEM stages.
        RdemStats s;
        if (lib_.world_stats(world_, &s) == RdemOk)
        {
            const scalar total = mesh_.time().elapsedClockTime();
            const scalar stages =
                s.time_neighbour_list + s.time_forces + s.time_integrate
              + s.time_locate + s.time_coupling + s.time_insertion;
            Info<< nl << "Time: " << total << " s wall, of which DEM calls "
                << demTime_ << " s (neighbour list " << s.time_neighbour_list
                << ", forces " << s.time_forces << ", integrate "
                << s.time_integrate << ", locate " << s.time_locate
                << ", coupling " << s.time_coupling << ", insertion "
                << s.time_insertion << ", other " << demTime_ - stages
                << ") and fluid " << max(total - (concurrent_ ? waitTime_ : demTime_), 0.0)
                << " s; " << s.n_builds << " neighbour-list builds" << endl;
            if (concurrent_)
            {
                Info<< "concurrentDem: the DEM calls ran beside the fluid;"
                    << " the fluid waited " << waitTime_ << " s for them"
                    << endl;
            }
        }
    }
    if (world_ && lib_.world_destroy)
    {
        lib_.world_destroy(world_);
    }
    // The library stays loaded until exit: unloading Rust's thread-local
    // destructors early is not worth the risk.
}


// * * * * * * * * * * * * * * * Member Functions  * * * * * * * * * * * * * //

void Foam::demCoupling::evolve
(
    const volVectorField& U,
    const volVectorField& gradp,
    const dimensionedScalar& rho,
    const volScalarField& nu,
    const scalar courant
)
{
    courant_ = courant;
    if (courant_ > warnCourant && !courantWarned_)
    {
        courantWarned_ = true;
        WarningInFunction
            << "the fluid's Courant number reached " << sig4(courant_).c_str()
            << " before the step to t = " << sig4(mesh_.time().value()).c_str()
            << " s (deltaT "
            << sig4(mesh_.time().deltaTValue()).c_str() << " s in system/controlDict): "
            << "the fluid is not resolved in time, and its velocity drives "
            << "the particles. Lower deltaT to about "
            << sig4(0.5*mesh_.time().deltaTValue()/courant_).c_str()
            << " s (Courant number 0.5), or set adjustTimeStep yes and "
            << "maxCo 0.5. Printed once." << endl;
    }

    // curl(U) only when the DEM needs it (lift on): a force switched off
    // costs nothing.
    tmp<volVectorField> tcurlU;
    const bool needsCurl = needsCurl_;
    if (needsCurl)
    {
        tcurlU = fvc::curl(U);
    }

    if (concurrent_)
    {
        launch(U, gradp, rho, nu, tcurlU);
        return;
    }

    // The DEM moves the particles in the fluid as it is now; in a
    // decomposed run, in the fluid gathered on the master
    const vectorField UG(gatherCells(U.primitiveField()));
    const vectorField gradpG(gatherCells(gradp.primitiveField()));
    const vectorField curlG
    (
        needsCurl ? gatherCells(tcurlU().primitiveField()) : vectorField()
    );
    const scalar nuMean = gAverage(nu.primitiveField());

    const auto start = std::chrono::steady_clock::now();
    if (demHere())
    {
        const char* call = "";
        check
        (
            advance
            (
                fluidFields(UG, gradpG, curlG, rho.value(), nuMean),
                mesh_.time().deltaTValue(),
                mesh_.time().value(),
                call
            ),
            call
        );
    }
    fetchExchange(alphaUpdate::filter);
    demTime_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    printStep(voidfraction_);
}


RdemFluid Foam::demCoupling::fluidFields
(
    const vectorField& U,
    const vectorField& gradp,
    const vectorField& curlU,
    const scalar rho,
    const scalar nu
) const
{
    RdemFluid f;
    f.u = reinterpret_cast<const double*>(U.cdata());
    f.grad_p = reinterpret_cast<const double*>(gradp.cdata());
    f.curl_u =
        curlU.empty() ? nullptr : reinterpret_cast<const double*>(curlU.cdata());
    f.n_cells = U.size();
    f.rho = rho;
    f.nu = nu;
    return f;
}


RdemStatus Foam::demCoupling::advance
(
    const RdemFluid& f,
    const scalar dt,
    const scalar t,
    const char*& call
)
{
    fpeGuard guard;
    call = "rdem_world_evolve";
    RdemStatus status = lib_.world_evolve(world_, &f, dt);
    if (status == RdemOk)
    {
        call = "rdem_world_set_time";
        status = lib_.world_set_time(world_, t);
    }
    return status;
}


void Foam::demCoupling::launch
(
    const volVectorField& U,
    const volVectorField& gradp,
    const dimensionedScalar& rho,
    const volScalarField& nu,
    const tmp<volVectorField>& tcurlU
)
{
    if (worker_.joinable())
    {
        FatalErrorInFunction
            << "concurrentDem: a DEM step is still running (the solver did"
            << " not call finish() after the fluid solve)" << nl
            << exit(FatalError);
    }

    // The fluid of this step takes the DEM's fields of the step before
    // (the first change of the void fraction in this step, so that its
    // old-time value, for d(alpha)/dt, is the one of the step before)
    voidfraction_ == voidfractionNext_();
    Ksl_ == KslNext_();
    Us_ == UsNext_();
    fExplicit_ == fExplicitNext_();

    // The DEM moves the particles in the fluid as it is now: copies, since
    // the fluid solve changes U meanwhile
    uBuf_ = U.primitiveField();
    gradpBuf_ = gradp.primitiveField();
    curlBuf_ = tcurlU.valid() ? tcurlU().primitiveField() : vectorField();
    asyncFluid_ =
        fluidFields
        (
            uBuf_, gradpBuf_, curlBuf_, rho.value(), gAverage(nu.primitiveField())
        );
    asyncDt_ = mesh_.time().deltaTValue();
    asyncTime_ = mesh_.time().value();
    asyncStatus_ = RdemOk;
    asyncError_.clear();

    deferDemMessages = true;
    worker_ = std::thread
    (
        [this]()
        {
            const auto start = std::chrono::steady_clock::now();
            asyncStatus_ = advance(asyncFluid_, asyncDt_, asyncTime_, asyncCall_);
            if (asyncStatus_ != RdemOk)
            {
                // The library keeps its last error per thread: take it here
                asyncError_ = lib_.last_error();
            }
            asyncSeconds_ =
                std::chrono::duration<double>
                (
                    std::chrono::steady_clock::now() - start
                ).count();
        }
    );
}


void Foam::demCoupling::finish()
{
    if (!worker_.joinable())
    {
        return;
    }
    const auto start = std::chrono::steady_clock::now();
    worker_.join();
    waitTime_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    deferDemMessages = false;
    flushDemMessages();
    demTime_ += asyncSeconds_;
    if (asyncStatus_ != RdemOk)
    {
        FatalErrorInFunction
            << "DEM (rust-dem) " << asyncCall_ << " failed:" << nl
            << "    " << asyncError_.c_str() << nl
            << courantCause().c_str()
            << exit(FatalError);
    }
    fetchExchangeInto
    (
        alphaUpdate::filter,
        voidfractionNext_(),
        KslNext_(),
        UsNext_(),
        fExplicitNext_()
    );
    printStep(voidfractionNext_());
}


void Foam::demCoupling::printStep(const volScalarField& alpha) const
{
    // The master prints; every rank takes part in the min and max of alpha
    const RdemStats s = stats();
    Info<< "DEM: particles " << s.n_particles
        << " (injected " << s.n_injected << ", removed " << s.n_removed;
    if (s.n_lost)
    {
        Info<< ", LOST THROUGH WALLS " << s.n_lost;
    }
    Info<< "), contacts " << s.n_contacts
        << ", sub-steps " << s.n_substeps
        << ", max overlap/r " << s.max_overlap_ratio
        << ", alpha in [" << gMin(alpha.primitiveField()) << ", "
        << gMax(alpha.primitiveField()) << "]";
    if (s.clipped_volume > 0)
    {
        Info<< ", volume clipped at alphaMin " << s.clipped_volume << " m3";
    }
    Info<< endl;
}


void Foam::demCoupling::laminarSwitch
(
    const surfaceScalarField& alphaPhi,
    const volScalarField& nu,
    volScalarField* nutPtr
)
{
    if (ReCrit_ <= 0)
    {
        return;
    }
    if (!nutPtr)
    {
        FatalIOErrorInFunction(couplingDict_)
            << "laminarSwitch: the turbulence model has no turbulent"
            << " viscosity nut to switch off (constant/turbulenceProperties"
            << " is laminar); remove laminarSwitch or choose a RAS model" << nl
            << exit(FatalIOError);
    }
    const label patchi = mesh_.boundaryMesh().findPatchID(bulkPatch_);
    const scalar flux = mag(gSum(alphaPhi.boundaryField()[patchi]));
    const scalar area = gSum(mesh_.magSf().boundaryField()[patchi]);
    const scalar Ubulk = flux/max(area, VSMALL);
    Re_ = Ubulk*bulkDiameter_/max(gAverage(nu.primitiveField()), VSMALL);

    if (Re_ < ReCrit_)
    {
        volScalarField& nut = *nutPtr;
        nut.primitiveFieldRef() = 0;
        for (auto& pf : nut.boundaryFieldRef())
        {
            pf == scalarField(pf.size(), 0);
        }
        Info<< "Laminar switch: bulk Re " << Re_ << " < " << ReCrit_
            << ": turbulent viscosity set to zero" << endl;
    }
}


RdemMonitorReport Foam::demCoupling::monitor(const RdemFlowSample& sample)
{
    RdemMonitorReport r{};
    if (demHere())
    {
        fpeGuard guard;
        check(lib_.world_monitor(world_, &sample, &r), "rdem_world_monitor");
    }
    if (parallel_)
    {
        // Every rank must take the master's decisions (stop, blocked)
        scalarList v
        ({
            scalar(r.enabled), scalar(r.blocked), scalar(r.newly_blocked),
            scalar(r.stop), r.blockage_time, r.reference_velocity,
            r.smoothed_velocity, r.injection_start, scalar(r.deposited),
            r.progress_interval
        });
        Pstream::scatter(v);
        r.enabled = int32_t(v[0]);
        r.blocked = int32_t(v[1]);
        r.newly_blocked = int32_t(v[2]);
        r.stop = int32_t(v[3]);
        r.blockage_time = v[4];
        r.reference_velocity = v[5];
        r.smoothed_velocity = v[6];
        r.injection_start = v[7];
        r.deposited = uint64_t(v[8]);
        r.progress_interval = v[9];
    }
    return r;
}


RdemStats Foam::demCoupling::stats() const
{
    // On the master only in a decomposed run (the other ranks get zeros:
    // they print nothing)
    RdemStats s{};
    if (demHere())
    {
        check(lib_.world_stats(world_, &s), "rdem_world_stats");
    }
    return s;
}


void Foam::demCoupling::write() const
{
    if (mesh_.time().writeTime() && demHere())
    {
        const fileName dir = demDir(mesh_.time().timeName());
        check(lib_.world_write(world_, dir.c_str()), "rdem_world_write");
    }
}


// ************************************************************************* //
