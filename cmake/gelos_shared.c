/* libgelos: every function comes from the folder libraries, linked in
 * whole; this unit only gives the shared library target a source. */
typedef int gelos_shared_unit_;
