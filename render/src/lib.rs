//! The feedback-view renderer. Built in the feedback-view issue; empty in the foundation.
