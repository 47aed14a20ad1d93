"""Chapter-only numerics: estimation code the chapters need that no lab asks for.

Everything a lab asks the student to write lives in that lab's reference
package (``nis_lab``, ``wls_lab``, ``irls_lab``) and is imported from there.
What is here is the rest: the scalar random-walk Kalman filter of Chapter 0's
opening figure and Overconfidence Meter (``random_walk``), Monte-Carlo
propagation and the closed-form curvature bias of Chapter 1 (``propagation``),
and the NIST StRD certified regression problems of Chapter 2 (``strd``).
"""
