//! LDPM facet law of the matrix (owner: matrix helper).
