"""The Dask cluster options of ``vce_sim batch`` and ``vce_sim tune``: a scheduler and its TLS.

A scheduler runs the code this process sends and sends back pickles this process loads
(``engine.executor``): name only a cluster of your own. With ``--tls-ca-file`` and
``--tls-cert`` (and ``--tls-key``) the connection is TLS with certificates on both sides
(``distributed.Security``, encryption required; the address ``tls://HOST:PORT``).
"""
from vce_ros.engine.executor import tls_security

TRUST = ("the scheduler and its workers run the code sent and return pickles loaded here: "
         "name only a cluster of your own")


def add_scheduler_arguments(parser, what):
    """Add ``--scheduler`` (help ``what``) and the ``--tls-*`` certificate options."""
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help=f"{what}; tcp://HOST:PORT, or tls://HOST:PORT with the --tls-* "
                        f"files ({TRUST})")
    parser.add_argument("--tls-ca-file", default=None, metavar="FILE",
                        help="CA certificate (PEM) the scheduler's certificate must be signed "
                        "by (TLS; default: no TLS)")
    parser.add_argument("--tls-cert", default=None, metavar="FILE",
                        help="this client's certificate (PEM) for TLS (default: none, no TLS)")
    parser.add_argument("--tls-key", default=None, metavar="FILE",
                        help="this client's private key (PEM) for TLS (default: in --tls-cert)")


def cluster_security(args):
    """The ``distributed.Security`` the parsed options ask for (None: no TLS)."""
    return tls_security(args.tls_ca_file, args.tls_cert, args.tls_key, args.scheduler)
