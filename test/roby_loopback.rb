# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
#
# Loaded into a real `roby run` (RUBYOPT="-r/path/roby_loopback.rb") so that
# every TCP listener it opens binds to 127.0.0.1: Roby's interface servers
# listen on all interfaces by default, and tests must stay on this machine.

require "socket"

module RobyLoopback
    HOST = "127.0.0.1"

    # TCPServer.new(port) and TCPServer.new(host, port) alike
    module TCPServerBind
        def initialize(*args)
            super(HOST, args.last)
        end
    end

    # Socket.tcp_server_sockets(port) and (host, port) alike
    module SocketServers
        def tcp_server_sockets(*args, &block)
            super(HOST, args.last, &block)
        end
    end
end

TCPServer.prepend RobyLoopback::TCPServerBind
Socket.singleton_class.prepend RobyLoopback::SocketServers
