//! Leaf helpers that know nothing of rendering: regular-file inputs ([`input`]), atomic output
//! pairs and signals ([`output`]), one-line messages ([`msg`]), checked writes to stdout and
//! stderr ([`stdio`]), the process's clocks and memory ([`sys`]), and the hash behind every
//! random stream ([`hash`]).

pub mod hash;
pub mod input;
pub mod msg;
pub mod output;
pub mod stdio;
pub mod sys;
